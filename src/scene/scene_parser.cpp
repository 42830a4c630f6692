// Scene file reader. Every key is checked: unknown keys, wrong types, missing
// units and out-of-range values are refused with the file, the key and the
// allowed range or values.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "params/constants.hpp"
#include "effects/effect_catalog.hpp"
#include "params/tube_params.hpp"
#include "scene/model_presets.hpp"
#include "scene/quantity.hpp"
#include "scene/scene.hpp"

namespace cntdem {
namespace {

std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

std::string join(const std::vector<std::string>& v) {
  std::string o;
  for (const auto& s : v) o += (o.empty() ? "" : ", ") + s;
  return o;
}

// Bounds that keep every later computation finite (cell-list extents, forces
// on a single element); far beyond any physical scene.
constexpr double kMaxCoordinate = 1e7;  // A (1 mm)
double max_action_magnitude(Dimension d) {
  switch (d) {
    case Dimension::Velocity: return 1e5;         // A/ps (1e7 m/s)
    case Dimension::AngularVelocity: return 1e3;  // rad/ps
    case Dimension::Force: return 1e5;            // eV/A
    case Dimension::Moment: return 1e7;           // eV
    default: return 1e12;
  }
}

// Reads one TOML table, remembering which keys were consumed so that unknown
// keys can be reported.
class Reader {
 public:
  Reader(const toml::table& t, std::string file, std::string prefix)
      : t_(t), file_(std::move(file)), prefix_(std::move(prefix)) {}

  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw SceneError(file_, path(key), what);
  }
  // Asking about a key makes it a known key of this table.
  bool has(const std::string& key) {
    seen_.insert(key);
    return t_.contains(key);
  }

  const toml::node* get(const std::string& key) {
    seen_.insert(key);
    return t_.get(key);
  }

  std::string str(const std::string& key, const std::string& def, const std::vector<std::string>& allowed = {}) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_string()) fail(key, "expected a string");
    std::string v = *n->value<std::string>();
    if (!allowed.empty()) {
      std::string list;
      for (const auto& a : allowed) {
        if (a == v) return v;
        list += (list.empty() ? "" : ", ") + a;
      }
      fail(key, "\"" + v + "\" is not one of: " + list);
    }
    return v;
  }
  std::string required_str(const std::string& key) {
    if (!has(key)) fail(key, "is required");
    return str(key, "");
  }

  long integer(const std::string& key, long def, long lo, long hi) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_integer()) fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    const long v = static_cast<long>(*n->value<int64_t>());
    if (v < lo || v > hi)
      fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
    return v;
  }

  double number(const std::string& key, double def, double lo, double hi) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_number()) fail(key, "expected a number in [" + fmt(lo) + ", " + fmt(hi) + "]");
    const double v = *n->value<double>();
    if (!(v >= lo && v <= hi)) fail(key, "must be in [" + fmt(lo) + ", " + fmt(hi) + "], got " + fmt(v));
    return v;
  }

  bool boolean(const std::string& key, bool def) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_boolean()) fail(key, "expected true or false");
    return *n->value<bool>();
  }

  double quantity_of(const toml::node* n, const std::string& key, Dimension d) const {
    if (!n->is_string())
      fail(key, std::string("a ") + dimension_name(d) + " needs a unit, as a string like \"10 " +
                    allowed_units(d).substr(0, allowed_units(d).find(',')) + "\" (units: " + allowed_units(d) + ")");
    try {
      return parse_quantity(*n->value<std::string>(), d);
    } catch (const std::invalid_argument& e) {
      fail(key, e.what());
    }
  }

  // lo/hi in internal units; `unit` only labels the range in messages.
  // lo and hi in `unit`, one of which is `scale` internal units (1 for the internal unit itself).
  double quantity(const std::string& key, Dimension d, double def, double lo, double hi, const std::string& unit,
                  double scale = 1.0) {
    const toml::node* n = get(key);
    if (!n) return def;
    const double v = quantity_of(n, key, d);
    if (!(v >= lo * scale && v <= hi * scale))
      fail(key, "must be in [" + fmt(lo) + " " + unit + ", " + fmt(hi) + " " + unit + "], got " + fmt(v / scale) + " " +
                    unit);
    return v;
  }

  Vector3 vector_quantity(const std::string& key, Dimension d, Vector3 def) {
    const toml::node* n = get(key);
    if (!n) return def;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3)
      fail(key, std::string("expected 3 ") + dimension_name(d) + "s like [\"0 A\", \"0 A\", \"0 A\"]");
    Vector3 out;
    for (int c = 0; c < 3; ++c) out[c] = quantity_of(a->get(c), key + "[" + std::to_string(c) + "]", d);
    return out;
  }

  Vector3 vector_number(const std::string& key, Vector3 def) {
    const toml::node* n = get(key);
    if (!n) return def;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(key, "expected 3 numbers like [1.0, 0.0, 0.0]");
    Vector3 out;
    for (int c = 0; c < 3; ++c) {
      const toml::node* e = a->get(c);
      if (!e->is_number()) fail(key, "expected 3 numbers like [1.0, 0.0, 0.0]");
      out[c] = *e->value<double>();
    }
    return out;
  }

  std::vector<std::string> strings(const std::string& key) {
    const toml::node* n = get(key);
    std::vector<std::string> out;
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(key, "expected an array of strings");
    for (const auto& e : *a) {
      if (!e.is_string()) fail(key, "expected an array of strings");
      out.push_back(*e.value<std::string>());
    }
    return out;
  }

  const toml::table* table(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return nullptr;
    if (!n->is_table()) fail(key, "expected a table [" + path(key) + "]");
    return n->as_table();
  }
  std::vector<const toml::table*> tables(const std::string& key) {
    const toml::node* n = get(key);
    std::vector<const toml::table*> out;
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(key, "expected an array of tables [[" + path(key) + "]]");
    for (const auto& e : *a) {
      if (!e.is_table()) fail(key, "expected an array of tables [[" + path(key) + "]]");
      out.push_back(e.as_table());
    }
    return out;
  }

  // A key read by its effect's schema (src/effects/): its allowed values,
  // range and unit live there, once.
  std::string choice(const KeySchema& k, const std::string& def) { return str(k.name, def, k.choices); }
  // A choice read into its enum (scene_types.hpp); `allowed` defaults to every spelling.
  template <class E>
  E choice(const std::string& key, E def, std::vector<std::string> allowed = names_of<E>()) {
    return *value_named<E>(str(key, name_of(def), allowed));
  }
  template <class E>
  E choice(const KeySchema& k, E def) {
    return choice<E>(k.name, def, k.choices);
  }
  double value(const KeySchema& k, double def) {
    return k.kind == KeySchema::Kind::Quantity
               ? quantity(k.name, k.dimension, def, k.lo, k.hi, k.unit, parse_quantity("1 " + k.unit, k.dimension))
               : number(k.name, def, k.lo, k.hi);
  }

  // The effect that owns a key of an effect section must be listed: a key
  // the scene would silently ignore is refused. `section` names the table.
  void require_owners(const std::string& section, const Scene& sc) const {
    for (const auto& [k, v] : t_) {
      const std::string key(k.str());
      for (const auto& e : effect_catalog())
        if (e.section == section && e.key(key) && !sc.has(e.name))
          fail(key, "given but effect \"" + e.name + "\" is not in scene.effects");
    }
  }

  // Refuses keys that were never asked for.
  void finish() const {
    for (const auto& [k, v] : t_) {
      const std::string key(k.str());
      if (!seen_.count(key)) {
        std::string known;
        for (const auto& s : seen_) known += (known.empty() ? "" : ", ") + s;
        fail(key, "unknown key (known here: " + known + ")");
      }
    }
  }

  const std::string& file() const { return file_; }

 private:
  const toml::table& t_;
  std::string file_, prefix_;
  std::set<std::string> seen_;
};

// The tube type: a preset, or wall chiralities with cells per element.
// `default_preset` applies when neither 'preset' nor 'walls' is given.
void read_tube_type(Reader& r, TubeSpec& t, const std::string& default_preset = "") {
  t.preset = r.str("preset", r.has("walls") ? "" : default_preset);
  if (r.has("walls")) {
    const toml::node* n = r.get("walls");
    const toml::array* a = n->as_array();
    if (!a || a->empty()) r.fail("walls", "expected chiralities like [[5,5],[10,10]]");
    for (const auto& w : *a) {
      const toml::array* p = w.as_array();
      if (!p || p->size() != 2 || !p->get(0)->is_integer() || !p->get(1)->is_integer())
        r.fail("walls", "expected chiralities like [[5,5],[10,10]]");
      // range-checked as 64-bit values, before narrowing to int
      const int64_t n1 = *p->get(0)->value<int64_t>(), m1 = *p->get(1)->value<int64_t>();
      if (n1 < 1 || n1 > 200 || m1 < 0 || m1 > n1) r.fail("walls", "each (n,m) needs 1 <= n <= 200 and 0 <= m <= n");
      t.walls.emplace_back(static_cast<int>(n1), static_cast<int>(m1));
    }
  }
  if (t.preset.empty() == t.walls.empty()) r.fail("preset", "give exactly one of 'preset' or 'walls'");
  t.cells_per_element = static_cast<int>(r.integer("cells_per_element", 2, 1, 64));
  t.moduli = r.str("moduli", "shell", {"shell"});
}

void read_tubes(Reader& root, Scene& sc) {
  const auto tubes = root.tables("tube");
  if (sc.generator.type != GeneratorType::None) {
    if (!tubes.empty()) root.fail("tube", "[[tube]] entries and a [generator] exclude each other");
    return;
  }
  if (tubes.empty()) root.fail("tube", "at least one [[tube]] is required (or a [generator])");
  for (std::size_t k = 0; k < tubes.size(); ++k) {
    Reader r(*tubes[k], root.file(), "tube[" + std::to_string(k) + "]");
    TubeSpec t;
    t.name = r.str("name", "tube" + std::to_string(k));
    read_tube_type(r, t);
    t.elements = static_cast<int>(r.integer("elements", 0, 2, 100000000));
    if (!t.elements) r.fail("elements", "is required: an integer in [2, 100000000]");
    t.center = r.vector_quantity("center", Dimension::Length, {0, 0, 0});
    for (int c = 0; c < 3; ++c)
      if (!(std::fabs(t.center[c]) <= kMaxCoordinate))
        r.fail("center", "each component must be within +-" + fmt(kMaxCoordinate / 1e7) + " mm (+-" +
                             fmt(kMaxCoordinate) + " A), got " + fmt(t.center[c]) + " A");
    t.direction = r.vector_number("direction", {1, 0, 0});
    const double dn =
        std::sqrt(t.direction[0] * t.direction[0] + t.direction[1] * t.direction[1] + t.direction[2] * t.direction[2]);
    if (!(dn > 1e-12) || !std::isfinite(dn)) r.fail("direction", "must be a nonzero finite vector");
    for (double& c : t.direction) c /= dn;
    t.periodic = r.boolean("periodic", false);
    r.finish();
    for (const auto& o : sc.tubes)
      if (o.name == t.name) r.fail("name", "duplicate tube name \"" + t.name + "\"");
    sc.tubes.push_back(t);
  }
}

void read_groups(Reader& root, Scene& sc) {
  const auto groups = root.tables("group");
  if (!groups.empty() && sc.generator.type != GeneratorType::None)
    root.fail("group", "groups name [[tube]] entries; a generator scene has none");
  for (std::size_t k = 0; k < groups.size(); ++k) {
    Reader r(*groups[k], root.file(), "group[" + std::to_string(k) + "]");
    GroupSpec g;
    g.name = r.required_str("name");
    const std::string tube = r.required_str("tube");
    g.tube = sc.tube_index(tube);
    if (g.tube < 0) r.fail("tube", "no tube named \"" + tube + "\"");
    const long n = sc.tubes[g.tube].elements;
    const toml::node* e = r.get("elements");
    if (!e) r.fail("elements", "is required: [first, last] element indices (negative counts from the end, -1 = last)");
    const toml::array* a = e->as_array();
    if (!a || a->size() != 2 || !a->get(0)->is_integer() || !a->get(1)->is_integer())
      r.fail("elements", "expected [first, last] integer element indices");
    long lo = *a->get(0)->value<int64_t>(), hi = *a->get(1)->value<int64_t>();
    if (lo < 0) lo += n;
    if (hi < 0) hi += n;
    if (lo < 0 || hi >= n || lo > hi)
      r.fail("elements",
             "indices must resolve to 0 <= first <= last < " + std::to_string(n) + " for tube \"" + tube + "\"");
    g.first = static_cast<int>(lo);
    g.last = static_cast<int>(hi);
    r.finish();
    if (sc.group(g.name)) r.fail("name", "duplicate group name \"" + g.name + "\"");
    sc.groups.push_back(g);
  }
}

ActionSpec read_action(Reader& r, const Scene& sc) {
  ActionSpec a;
  if (!r.has("type")) r.fail("type", "is required: one of " + join(names_of<ActionType>()));
  a.type = r.choice<ActionType>("type", ActionType::Fix);
  const ActionTypeInfo& info = action_info(a.type);
  if (info.target == ActionTypeInfo::Target::Box) {
    a.axis = r.choice<Axis>("axis", Axis::X);
    if (!r.has("axis")) r.fail("axis", "is required: x, y or z (a periodic direction of the box)");
    if (r.has("strain") == r.has("strain_rate"))
      r.fail("strain", "give either 'strain' (reached at the stage's end) or 'strain_rate', not both or neither");
    a.strain = r.number("strain", 0, -0.9, 10);
    a.strain_rate = r.quantity("strain_rate", Dimension::Rate, 0, -10, 10, "1/ps");
    if (r.has("strain") && a.strain == 0) r.fail("strain", "must not be 0");
    if (r.has("strain_rate") && a.strain_rate == 0) r.fail("strain_rate", "must not be 0");
    a.remap = r.choice<BoxRemap>("remap", BoxRemap::Affine);
  } else if (info.target == ActionTypeInfo::Target::Tube) {
    const std::string tube = r.required_str("tube");
    a.tube = sc.tube_index(tube);
    if (a.tube < 0) r.fail("tube", "no tube named \"" + tube + "\"");
    a.overlap = r.quantity("overlap", Dimension::Length, 0, 0, 1e9, "A");
    a.layer_gap = r.quantity("layer_gap", Dimension::Length, 0, 1e-3, 1e4, "A");
    if (!r.has("layer_gap"))
      r.fail("layer_gap", "is required (centre distance of the overlapping ends, e.g. \"2.4 nm\")");
  } else {
    a.group = r.required_str("group");
    if (!sc.group(a.group)) r.fail("group", "no group named \"" + a.group + "\"");
    if (a.type == ActionType::Fix) a.dofs = r.choice<DofSet>("dofs", DofSet::All);
    if (info.has_value) {
      const Dimension d = info.value_dimension;
      if (!r.has("value")) r.fail("value", "is required: 3 components with units");
      a.value = r.vector_quantity("value", d, {0, 0, 0});
      const double vmax = max_action_magnitude(d);
      for (int c = 0; c < 3; ++c)
        if (!(std::fabs(a.value[c]) <= vmax))
          r.fail("value", "each component must be within +-" + fmt(vmax) + " " + info.value_unit + ", got " +
                              fmt(a.value[c]) + " " + info.value_unit);
    }
    if (info.rampable) a.ramp = r.choice<Ramp>("ramp", Ramp::None);
  }
  r.finish();
  return a;
}

// A [damping] table (the scene's or a stage's); values left out keep the
// defaults passed in. Damping of an effect the scene does not list is refused.
void read_damping(Reader& r, const Scene& sc, double& local_alpha, double& viscous_rate) {
  r.require_owners("damping", sc);
  local_alpha = r.value(*find_effect("local_damping")->key("local_alpha"), local_alpha);
  viscous_rate = r.value(*find_effect("viscous_damping")->key("viscous_rate"), viscous_rate);
  r.finish();
}

// How a stage advances: damped dynamics, or FIRE minimisation with its
// [stage.fire] parameters. FIRE is a minimiser, so prescribed motions and
// damping, which have no meaning there, are refused.
void read_stage_method(Reader& r, const std::string& file, StageSpec& s) {
  s.method = r.choice<StageMethod>("method", StageMethod::Dynamics);
  const toml::table* f = r.table("fire");
  if (f && s.method != StageMethod::Fire) r.fail("fire", "given but the stage's method is not \"fire\"");
  if (s.method != StageMethod::Fire) return;
  if (r.has("damping")) r.fail("damping", "a \"fire\" stage runs without damping (FIRE steers the velocities itself)");
  std::string allowed;
  for (const auto& t : kActionTypes)
    if (t.in_fire) allowed += (allowed.empty() ? "" : ", ") + std::string(name_of(t.type));
  for (const auto& a : s.actions)
    if (!action_info(a.type).in_fire)
      r.fail("action", "a \"fire\" stage allows only " + allowed + " actions, not \"" + name_of(a.type) + "\"");
  if (!f) return;
  Reader fr(*f, file, r.path("fire"));
  auto& p = s.fire;
  p.dt_max = fr.number("dt_max", p.dt_max, 0.01, 2.0);
  p.dt_start = fr.number("dt_start", p.dt_start, 0.0, p.dt_max);
  p.dt_min = fr.number("dt_min", p.dt_min, 1e-4, p.dt_max);
  p.alpha_start = fr.number("alpha_start", p.alpha_start, 0.0, 1.0);
  p.f_alpha = fr.number("f_alpha", p.f_alpha, 0.0, 1.0);
  p.f_inc = fr.number("f_inc", p.f_inc, 1.0, 2.0);
  p.f_dec = fr.number("f_dec", p.f_dec, 0.01, 1.0);
  p.n_delay = static_cast<int>(fr.integer("n_delay", p.n_delay, 0, 1000));
  fr.finish();
}

void read_stages(Reader& root, Scene& sc) {
  const auto stages = root.tables("stage");
  if (stages.empty()) root.fail("stage", "at least one [[stage]] is required");
  for (std::size_t k = 0; k < stages.size(); ++k) {
    Reader r(*stages[k], root.file(), "stage[" + std::to_string(k) + "]");
    StageSpec s;
    s.name = r.str("name", "stage" + std::to_string(k));
    s.steps = r.integer("steps", 0, 1, 10000000000L);
    if (!s.steps) r.fail("steps", "is required: an integer in [1, 1e10]");
    s.until_max_force = r.quantity("until_max_force", Dimension::Force, 0, 0, 1e6, "eV/A");
    s.min_steps = r.integer("min_steps", 0, 0, s.steps);
    // a stage may retune (or switch off, with 0) the damping effects the scene lists
    if (const toml::table* d = r.table("damping")) {
      Reader dr(*d, root.file(), r.path("damping"));
      read_damping(dr, sc, s.local_alpha, s.viscous_rate);
    }
    if (const toml::table* th = r.table("thermostat")) {  // the stage's bath temperature, or a ramp
      Reader tr(*th, root.file(), r.path("thermostat"));
      if (!sc.has("thermostat")) tr.fail("temperature", "given but effect \"thermostat\" is not in scene.effects");
      const KeySchema& k = *find_effect("thermostat")->key("temperature");
      s.temperature = tr.value(k, -1);
      KeySchema end = k;
      end.name = "temperature_end";
      s.temperature_end = tr.value(end, -1);
      if (s.temperature_end >= 0 && s.temperature < 0)
        tr.fail("temperature_end", "needs 'temperature' (the ramp's start) in the same table");
      tr.finish();
    }
    const auto acts = r.tables("action");
    for (std::size_t a = 0; a < acts.size(); ++a) {
      Reader ar(*acts[a], root.file(), r.path("action[" + std::to_string(a) + "]"));
      s.actions.push_back(read_action(ar, sc));
      // the helix path starts from the tube exactly as built
      if (s.actions.back().type == ActionType::BendLoop && k > 0)
        ar.fail("type", "bend_loop must be in the first stage: it starts from the straight tube as built");
    }
    read_stage_method(r, root.file(), s);
    r.finish();
    sc.stages.push_back(s);
  }
}

// The accuracy knobs of the vdW model (docs/vdw_pair_rules.md).
// Their defaults are the [model] preset's (read_model), set before this runs.
void read_vdw_accuracy(Reader& r, Scene& sc) {
  const EffectSchema& e = *find_effect("vdw");
  sc.vdw.rule = r.choice(*e.key("rule"), sc.vdw.rule);
  sc.vdw.energy = r.choice(*e.key("energy"), sc.vdw.energy);
  sc.vdw.cutoff = r.choice(*e.key("cutoff"), sc.vdw.cutoff);
  if (r.has("taper_width") && sc.vdw.cutoff != VdwCutoff::Tapered)
    r.fail("taper_width", "given but cutoff is not \"tapered\"");
  // upper end checked against the tube when the model is built (below cutoff - L0)
  sc.vdw.taper_width = r.value(*e.key("taper_width"), 0);
}

// [model] preset: the accuracy knobs' defaults (src/scene/model_presets.hpp);
// "recommended" when the table is absent. The knobs' own keys still override.
void read_model(Reader& root, Scene& sc) {
  std::string name = "recommended";
  if (const toml::table* t = root.table("model")) {
    Reader r(*t, root.file(), "model");
    std::vector<std::string> allowed;
    for (const auto& p : model_presets()) allowed.push_back(p.name);
    name = r.str("preset", name, allowed);
    r.finish();
  }
  const ModelPreset* p = find_model_preset(name);
  sc.model = p->name;
  sc.vdw.rule = p->vdw_rule;
  sc.vdw.energy = p->vdw_energy;
  sc.vdw.cutoff = p->vdw_cutoff;
  sc.time.safety = p->time_safety;
}

// [precision]: the scalar the force laws are evaluated in. "single" (float state too) is
// refused by name: float positions resolve ~6e-8 of their magnitude, 6e-6 A at 100 A, while
// a step moves an element by ~1e-5 A or less, so the motion itself would be rounded away.
void read_precision(Reader& r, Scene& sc) {
  const toml::node* n = r.get("forces");
  if (n && n->is_string() && *n->value<std::string>() == "single")
    r.fail("forces",
           "\"single\" is not offered (float positions cannot resolve one step's motion, ~1e-5 A, at "
           "coordinates of ~100 A); allowed: double, mixed (force laws in float, state and sums in double)");
  sc.precision.forces = r.choice<ForcePrecision>("forces", ForcePrecision::Double);
  r.finish();
}

// ---- [box], [generator] and --set overrides ---------------------------------

void read_box(Reader& root, Scene& sc) {
  const toml::table* t = root.table("box");
  if (!t) return;
  if (sc.generator.type != GeneratorType::None)
    root.fail("box", "the generator sets the box: give [box] or [generator], not both");
  Reader r(*t, root.file(), "box");
  BoxSpec& b = sc.box;
  b.given = true;
  const bool corners = r.has("lo") || r.has("hi");
  if (corners == r.has("size")) r.fail("size", "give either 'lo' and 'hi', or 'size' (and optionally 'center')");
  if (corners) {
    if (!r.has("lo") || !r.has("hi"))
      r.fail(r.has("lo") ? "hi" : "lo", "is required with '" + std::string(r.has("lo") ? "lo" : "hi") + "'");
    if (r.has("center")) r.fail("center", "goes with 'size', not with 'lo' and 'hi'");
    b.lo = r.vector_quantity("lo", Dimension::Length, {0, 0, 0});
    b.hi = r.vector_quantity("hi", Dimension::Length, {0, 0, 0});
  } else {
    const Vector3 size = r.vector_quantity("size", Dimension::Length, {0, 0, 0});
    const Vector3 c = r.vector_quantity("center", Dimension::Length, {0, 0, 0});
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = c[k] - 0.5 * size[k];
      b.hi[k] = c[k] + 0.5 * size[k];
    }
  }
  static const char* axis = "xyz";
  for (int k = 0; k < 3; ++k)
    if (!(b.hi[k] > b.lo[k]) || !std::isfinite(b.hi[k] - b.lo[k]) || b.hi[k] - b.lo[k] > 1e9)
      r.fail(corners ? "hi" : "size", std::string("the box edge along ") + axis[k] +
                                          " must be positive and at most 1e9 A, got " + fmt(b.hi[k] - b.lo[k]) + " A");
  for (const auto& e : r.strings("periodic")) {
    const std::size_t k = std::string("xyz").find(e);
    if (e.size() != 1 || k == std::string::npos) r.fail("periodic", "\"" + e + "\" is not one of: x, y, z");
    if (b.periodic[k]) r.fail("periodic", "\"" + e + "\" given twice");
    b.periodic[k] = true;
  }
  r.finish();
}

void read_generator(Reader& root, Scene& sc) {
  const toml::table* t = root.table("generator");
  if (!t) return;
  Reader r(*t, root.file(), "generator");
  GeneratorSpec& g = sc.generator;
  if (!r.has("type")) r.fail("type", "is required: one of " + join(names_of<GeneratorType>()));
  g.type = r.choice<GeneratorType>("type", GeneratorType::Film);
  g.elements = r.integer("elements", 0, 100, 200000000L);
  if (!g.elements) r.fail("elements", "is required: the target element count, an integer in [100, 2e8]");
  g.seed = static_cast<unsigned long long>(r.integer("seed", 1, 0, INT64_MAX));
  g.tube.name = "generated";
  read_tube_type(r, g.tube, "paper-mwcnt");
  const long default_tube = g.type == GeneratorType::Bundle ? 25 : 50;
  g.tube_elements = static_cast<int>(r.integer("tube_elements", default_tube, 2, 1000000));
  if (g.type == GeneratorType::Film) {
    g.layers = static_cast<int>(r.integer("layers", 4, 1, 10000));
    g.coverage = r.number("coverage", 0.25, 0.01, 0.5);
  } else if (g.type == GeneratorType::Agglomerate) {
    g.volume_fraction = r.number("volume_fraction", 0.02, 1e-4, 0.1);
  }
  r.finish();
}

std::string trim(const std::string& v) {
  const auto a = v.find_first_not_of(" \t"), b = v.find_last_not_of(" \t");
  return a == std::string::npos ? "" : v.substr(a, b - a + 1);
}

// Applies one "a.b[2].c=value" override to the parsed document. Missing
// tables on the way are created; the value is TOML (42, true, "5 A",
// ["x","y"]) or, when it does not parse as TOML, a plain string.
// The name of a control character for messages ("newline", "U+0007").
std::string control_name(unsigned char c) {
  if (c == '\n') return "a newline";
  if (c == '\r') return "a carriage return";
  if (c == '\t') return "a tab";
  char b[16];
  std::snprintf(b, sizeof b, "U+%04X", static_cast<unsigned>(c));
  return std::string("the control character ") + b;
}

// Control characters replaced by '?', for text that goes into a one-line comment.
std::string one_line(std::string v) {
  for (char& c : v)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return v;
}

// Whether text is well-formed UTF-8 (TOML text must be).
bool valid_utf8(const std::string& v) {
  for (std::size_t k = 0; k < v.size();) {
    const auto c = static_cast<unsigned char>(v[k]);
    const int len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    if (!len || k + len > v.size() || (len == 2 && c < 0xc2)) return false;
    for (int j = 1; j < len; ++j)
      if ((static_cast<unsigned char>(v[k + j]) >> 6) != 0x2) return false;
    k += len;
  }
  return true;
}

// An override is one line: a newline would let the value text carry further
// keys (`scene.name="a"` + newline + `stage[0].steps=5`), which the parse of the
// value would drop or take in silently, and would break the comment line that
// records the overrides in the scene as run.
void check_override_text(const std::string& spec, const std::string& source) {
  for (std::size_t k = 0; k < spec.size(); ++k) {
    const auto c = static_cast<unsigned char>(spec[k]);
    if (c < 0x20 || c == 0x7f)
      throw SceneError(
          source, "--set " + one_line(spec),
          "contains " + control_name(c) + " at character " + std::to_string(k + 1) +
              "; an override is one line, key=value with a single value (give several --set for several keys)");
  }
  if (!valid_utf8(spec)) {
    std::string shown = spec;
    for (char& c : shown)
      if (static_cast<unsigned char>(c) >= 0x80) c = '?';
    throw SceneError(source, "--set " + shown, "is not valid UTF-8 text (a scene file is UTF-8)");
  }
}

void apply_override(toml::table& doc, const std::string& spec, const std::string& source) {
  check_override_text(spec, source);
  const std::string where = "--set " + spec;
  const auto eq = spec.find('=');
  if (eq == std::string::npos)
    throw SceneError(source, where, "expected section.key=value, e.g. generator.elements=100000");
  const std::string path = trim(spec.substr(0, eq));
  const std::string text = trim(spec.substr(eq + 1));
  std::vector<std::string> parts;
  std::size_t at = 0;
  while (true) {
    const auto dot = path.find('.', at);
    parts.push_back(path.substr(at, dot == std::string::npos ? std::string::npos : dot - at));
    if (dot == std::string::npos) break;
    at = dot + 1;
  }
  toml::table holder;  // holder["v"] is the value
  try {
    holder = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    holder = toml::table{};
    holder.insert("v", text);
  }
  // the value text must be one value, not a document that adds keys of its own
  if (holder.size() != 1 || !holder.get("v"))
    throw SceneError(source, where,
                     "the value must be a single TOML value (42, true, \"5 A\", [1, 2]), not several keys");
  toml::table* t = &doc;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    std::string key = parts[k];
    long index = -1;
    const auto br = key.find('[');
    if (br != std::string::npos) {
      char* end = nullptr;
      index = std::strtol(key.c_str() + br + 1, &end, 10);
      if (key.back() != ']' || end != key.c_str() + key.size() - 1 || index < 0)
        throw SceneError(source, where, "'" + key + "': an index is written name[k] with k >= 0");
      key = key.substr(0, br);
    }
    if (key.empty() || key.find_first_of(" \t\"'") != std::string::npos)
      throw SceneError(source, where, "expected section.key=value, e.g. generator.elements=100000");
    const bool last = k + 1 == parts.size();
    if (last && index < 0) {
      t->insert_or_assign(key, std::move(*holder.get("v")));
      return;
    }
    if (last) throw SceneError(source, where, "the last part names a key, not an array entry");
    toml::node* n = t->get(key);
    if (index >= 0) {
      toml::array* a = n ? n->as_array() : nullptr;
      if (!a || index >= static_cast<long>(a->size()) || !a->get(index)->is_table())
        throw SceneError(source, where, "'" + key + "' has no table entry [" + std::to_string(index) + "]");
      t = a->get(index)->as_table();
    } else if (n) {
      if (!n->is_table()) throw SceneError(source, where, "'" + key + "' is not a table");
      t = n->as_table();
    } else {
      t = t->insert(key, toml::table{}).first->second.as_table();
    }
  }
}

// ---- cross-checks: what no single key shows -------------------------------

// The scene name is the default output folder, out/<name>.
void check_scene_name(const std::string& file, const std::string& name) {
  bool ok = !name.empty() && name.size() <= 128 && name[0] != '.';
  for (const char ch : name)
    ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.');
  if (!ok)
    throw SceneError(file, "scene.name",
                     "\"" + name +
                         "\" cannot name the output folder: use 1-128 letters, digits, '-', '_' or '.', "
                         "not starting with '.'");
}

// The vdW model of a tube type must have its well inside the cutoff, and a
// tapered cutoff must start outside the well. Both depend on the outer wall's
// radius r: the cutoff is 2R = 5r while the equilibrium centre distance is
// L0 = 2r + g0 with a wall gap g0 ~ 3.58 A, so a thin tube has its well beyond
// the cutoff (r < g0/3), or the default taper (20% of the cutoff = r) reaching
// into it (r < g0/2). Checked here, before any run, so that the message names
// the tube's key rather than vdw.taper_width, which the user may never have
// written.
void check_vdw_reach(const Scene& sc, const TubeParams& p, const std::string& base, const std::string& key) {
  const double gap = p.L0 - 2.0 * p.tube_radius;  // equilibrium wall gap, ~3.58 A for every tube
  const double ratio = p.cutoff / p.tube_radius;  // 2R / r (5 for wall sets)
  std::string outer = "the tube";
  if (!p.walls.empty())
    outer = "the outer wall (" + std::to_string(p.walls.back().n) + "," + std::to_string(p.walls.back().m) + ")";
  const std::string geometry = outer + " has radius r = " + fmt(p.tube_radius) +
                               " A, so the vdW cutoff is 2R = " + fmt(p.cutoff) +
                               " A and the equilibrium centre distance L0 = " + fmt(p.L0) + " A";
  if (!(p.L0 < p.cutoff))
    throw SceneError(sc.source, key,
                     geometry +
                         ": the vdW well lies beyond the cutoff, so these tubes could only repel; with the "
                         "\"vdw\" effect the outer wall needs r > " +
                         fmt(gap / (ratio - 2.0)) +
                         " A (e.g. (2,2), (4,0) or wider), or leave \"vdw\" out of scene.effects");
  if (sc.vdw.cutoff != VdwCutoff::Tapered) return;
  const double room = p.cutoff - p.L0;  // the taper has to fit between the well and the cutoff
  const double width = sc.vdw.taper_width > 0 ? sc.vdw.taper_width : 0.2 * p.cutoff;
  if (width < room) return;
  // a width given too large for a tube that has room for a taper (0.1 A is the
  // least allowed) is the width's fault: the vdW stage names vdw.taper_width
  // when it builds the model (src/run/vdw_stage.hpp)
  if (sc.vdw.taper_width > 0 && room > 0.1) return;
  const bool given = sc.vdw.taper_width > 0;
  const double r_min = given ? (gap + width) / (ratio - 2.0) : gap / (0.8 * ratio - 2.0);
  throw SceneError(sc.source, key,
                   geometry +
                       ": the tapered vdW cutoff (vdw.cutoff = \"tapered\", the \"recommended\" model's default) "
                       "needs its taper, " +
                       fmt(width) + " A" + (given ? "" : " by default (20% of the cutoff)") +
                       ", to fit between L0 and the cutoff, which are only " + fmt(room) +
                       " A apart; use an outer wall with r > " + fmt(r_min) + " A" +
                       (given ? "" : " (e.g. (3,3), (5,0) or wider)") + ", " +
                       (room > 0.1 ? "vdw.taper_width below " + fmt(room) + " A, " : "") + "or vdw.cutoff = \"hard\"");
}

// The critical step (TubeParams::dt_critical) comes from the bond's axial,
// shear, bending and twist modes. An element much longer than its radius (many
// cells per element) has a faster one: a shear of the bond turns both elements
// with the lever arm T, a mode of time scale t_sr = sqrt(I / (k_s A T^2)),
// which leapfrog follows only while dt < 2 t_sr (measured: (5,5) tubes blow up
// from 17 cells per element at 0.8 x the critical step, 2.09 t_sr; with local
// damping, as for the critical step, the limit shrinks by sqrt(1 + alpha)).
// Such runs used to blow up within steps, blamed on the time step; they are
// refused here with the cause, a little (5%) before the limit. Normal tubes
// are far from it (the paper's: dt ~ 0.2 t_sr); time.allow_above_critical
// lets a scene through, as for the critical step.
void check_element_coarseness(const Scene& sc, const TubeParams& p, const TubeSpec& t, const std::string& base) {
  if (!sc.has("bonds") || sc.time.allow_above_critical) return;
  const double t_sr =
      std::sqrt(p.inertia / (p.ks * p.area * p.spacing * p.spacing)) * constants::ps_per_sqrt_amu_A2_per_eV;
  // the step the run takes (src/run/simulation.hpp choose_time_step)
  double damping = 1.0;
  if (sc.has("local_damping")) {
    double alpha = sc.damping.local_alpha;
    for (const auto& st : sc.stages) alpha = std::max(alpha, st.local_alpha);
    damping = std::sqrt(1.0 + alpha);
  }
  const bool given = sc.time.dt > 0;
  const double dt = given ? sc.time.dt : sc.time.safety * p.dt_critical / damping;
  const double limit = 0.95 * 2.0 * t_sr / damping;
  if (dt <= limit) return;
  const std::string mode = "the element spacing T = " + fmt(p.spacing) + " A is " + fmt(p.spacing / p.radius) +
                           " x the element radius R = " + fmt(p.radius) +
                           " A, so a shear of the bond turns the elements "
                           "fast (sqrt(I/(k_s A T^2)) = " +
                           fmt(t_sr * 1e3) + " fs): the integration is stable only for dt below " + fmt(limit * 1e3) +
                           " fs" + (damping > 1 ? " (with local damping)" : "") +
                           ", which the critical step does not see; dt = " + fmt(dt * 1e3) + " fs";
  if (given)
    throw SceneError(
        sc.source, "time.dt",
        "for " + base + ", " + mode + " would blow up within steps; use dt <= " + fmt(std::floor(limit * 1e4) / 10) +
            " fs (this limit does not depend on the cells per element), or set allow_above_critical = true");
  const int max_cells = static_cast<int>(std::floor(t.cells_per_element * limit / dt));
  throw SceneError(
      sc.source, base + ".cells_per_element",
      std::to_string(t.cells_per_element) + " cells per element: " + mode + " (" + fmt(sc.time.safety) +
          " x the critical step) would blow up within steps; use at most " + std::to_string(std::max(1, max_cells)) +
          " cells per element, time.safety <= " + fmt(std::floor(1000.0 * sc.time.safety * limit / dt) / 1000.0) +
          ", or time.allow_above_critical = true");
}

// Every tube must come out physical: a known preset or a consistent wall set,
// and positive, finite masses, radii and stiffnesses.
std::vector<double> check_tube_parameters(const Scene& sc) {
  std::vector<double> spacing;
  long total = 0;
  const bool generated = sc.generator.type != GeneratorType::None;
  const std::size_t ntypes = generated ? 1 : sc.tubes.size();
  for (std::size_t k = 0; k < ntypes; ++k) {
    const TubeSpec& t = generated ? sc.generator.tube : sc.tubes[k];
    const std::string base = generated ? std::string("generator") : "tube[" + std::to_string(k) + "]";
    const std::string key = base + "." + (t.preset.empty() ? "walls" : "preset");
    TubeParams p;
    try {
      // the parameters the run builds (src/system/system_builder.cpp), cells included
      p = t.preset.empty() ? tube_from_walls(t.walls, t.cells_per_element, ModuliSource::ShellTheory)
                           : tube_preset(t.preset, t.cells_per_element);
    } catch (const std::invalid_argument& e) {
      throw SceneError(sc.source, key, e.what());
    }
    const std::pair<const char*, double> derived[] = {{"element mass (amu)", p.mass},
                                                      {"element radius R (A)", p.radius},
                                                      {"moment of inertia (amu A^2)", p.inertia},
                                                      {"bond length T (A)", p.spacing},
                                                      {"bond radius (A)", p.bond_radius},
                                                      {"k_n (eV/A^4)", p.kn},
                                                      {"k_s (eV/A^4)", p.ks},
                                                      {"bond area (A^2)", p.area},
                                                      {"bond bending inertia (A^4)", p.bend_inertia},
                                                      {"bond polar inertia (A^4)", p.polar_inertia},
                                                      {"tube radius r (A)", p.tube_radius},
                                                      {"vdW well depth eps' (eV)", p.eps_prime},
                                                      {"vdW constant A", p.A},
                                                      {"vdW constant B", p.B},
                                                      {"critical time step (ps)", p.dt_critical}};
    for (const auto& [what, v] : derived)
      if (!(v > 0 && std::isfinite(v)))
        throw SceneError(
            sc.source, key,
            std::string("gives a tube whose ") + what + " is " + fmt(v) + "; it must be positive and finite");
    if (sc.has("vdw")) check_vdw_reach(sc, p, base, key);
    check_element_coarseness(sc, p, t, base);
    spacing.push_back(p.spacing);
    total += t.elements;
  }
  if (total > 200000000L)
    throw SceneError(sc.source, "tube",
                     "the tubes have " + std::to_string(total) + " elements in all; at most 2e8 are supported");
  return spacing;
}

// Two tubes on one line whose element ranges overlap would put elements on
// top of each other (crossing tubes are fine: the vdW core pushes them apart).
void check_coincident_tubes(const Scene& sc, const std::vector<double>& spacing) {
  for (std::size_t a = 0; a < sc.tubes.size(); ++a)
    for (std::size_t b = a + 1; b < sc.tubes.size(); ++b) {
      const TubeSpec &ta = sc.tubes[a], &tb = sc.tubes[b];
      const Vector3& u = ta.direction;
      const double dot = u[0] * tb.direction[0] + u[1] * tb.direction[1] + u[2] * tb.direction[2];
      if (std::fabs(std::fabs(dot) - 1.0) > 1e-12) continue;  // not parallel
      double d[3], along = 0;
      for (int c = 0; c < 3; ++c) {
        d[c] = tb.center[c] - ta.center[c];
        along += d[c] * u[c];
      }
      double off2 = 0;
      for (int c = 0; c < 3; ++c) off2 += (d[c] - along * u[c]) * (d[c] - along * u[c]);
      const double half_a = 0.5 * (ta.elements - 1) * spacing[a], half_b = 0.5 * (tb.elements - 1) * spacing[b];
      if (off2 < 1e-6 && std::fabs(along) <= half_a + half_b)
        throw SceneError(
            sc.source, "tube[" + std::to_string(b) + "].center",
            "tube \"" + tb.name + "\" lies on the axis of tube \"" + ta.name +
                "\" and overlaps it: their elements would sit inside each other; move it sideways or along the axis");
    }
}

// Within a stage, each degree of freedom of an element takes at most one
// kinematic constraint (fix, velocity, angular_velocity, bend_loop): a second
// one would silently overwrite the first.
void check_kinematic_conflicts(const Scene& sc) {
  struct Drive {
    std::size_t action;
    int tube, first, last, dofs;
    ActionType type;
  };
  auto dof_names = [](int m) {
    std::string o;
    if (m & kDofTranslation) o += "translation";
    if (m & kDofRotation) o += o.empty() ? "rotation" : " and rotation";
    return o;
  };
  for (std::size_t k = 0; k < sc.stages.size(); ++k) {
    std::vector<Drive> drives;
    const auto& acts = sc.stages[k].actions;
    for (std::size_t i = 0; i < acts.size(); ++i) {
      const ActionSpec& a = acts[i];
      Drive d{i, a.tube, 0, 0, 0, a.type};
      const ActionTypeInfo& info = action_info(a.type);
      if (info.load || info.target == ActionTypeInfo::Target::Box) continue;  // loads add up; the box is no DOF
      d.dofs = held_dofs(a);
      if (info.target == ActionTypeInfo::Target::Tube) {
        d.first = 0;
        d.last = sc.tubes[a.tube].elements - 1;
      } else {
        const GroupSpec* g = sc.group(a.group);
        d.tube = g->tube;
        d.first = g->first;
        d.last = g->last;
      }
      for (const Drive& o : drives) {
        const int shared = o.dofs & d.dofs;
        if (o.tube != d.tube || !shared || o.last < d.first || d.last < o.first) continue;
        throw SceneError(sc.source, "stage[" + std::to_string(k) + "].action[" + std::to_string(i) + "]",
                         std::string(name_of(a.type)) + " drives the " + dof_names(shared) + " of elements " +
                             std::to_string(std::max(o.first, d.first)) + ".." +
                             std::to_string(std::min(o.last, d.last)) + " of tube \"" + sc.tubes[d.tube].name +
                             "\", which stage[" + std::to_string(k) + "].action[" + std::to_string(o.action) + "] (" +
                             name_of(o.type) +
                             ") already drives; give each degree of freedom at most one constraint per stage");
      }
      drives.push_back(d);
    }
  }
}

}  // namespace

int Scene::tube_index(const std::string& n) const {
  for (std::size_t k = 0; k < tubes.size(); ++k)
    if (tubes[k].name == n) return static_cast<int>(k);
  return -1;
}
const GroupSpec* Scene::group(const std::string& n) const {
  for (const auto& g : groups)
    if (g.name == n) return &g;
  return nullptr;
}

Scene parse_scene(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  toml::table doc;
  try {
    doc = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw SceneError(source, "line " + std::to_string(e.source().begin.line),
                     std::string("TOML syntax error: ") + std::string(e.description()));
  }
  Scene sc;
  sc.source = source;
  sc.text = text;
  if (!overrides.empty()) {
    for (const auto& o : overrides) apply_override(doc, o, source);
    // the scene as run: the document with the overrides (comments are lost)
    std::ostringstream o;
    o << "# " << one_line(source) << " with";
    for (const auto& ov : overrides) o << " --set " << ov;
    o << "\n" << doc << "\n";
    sc.text = o.str();
    sc.overrides = overrides;
    // the scene as run is written to DIR/scene.toml to rerun it: it must read
    // back (a value that is not valid UTF-8, taken as a string, would not)
    try {
      (void)toml::parse(sc.text, source);
    } catch (const toml::parse_error& e) {
      throw SceneError(source, "--set",
                       "the scene with the overrides does not read back as TOML (" + std::string(e.description()) +
                           "); give values as valid UTF-8 text");
    }
  }
  Reader root(doc, source, "");

  if (const toml::table* t = root.table("scene")) {
    Reader r(*t, source, "scene");
    sc.name = r.str("name", "scene");
    sc.description = r.str("description", "");
    for (const auto& e : r.strings("effects")) {
      if (!find_effect(e))
        r.fail("effects", "unknown effect \"" + e + "\" (known: " + effect_names() + "; see cntdem effects)");
      sc.effects.insert(e);
    }
    for (const auto& e : sc.effects)
      for (const auto& need : find_effect(e)->required_effects)
        if (!sc.has(need)) r.fail("effects", "\"" + e + "\" needs \"" + need + "\" listed too (see cntdem effects)");
    sc.analysis = r.choice<Analysis>("analysis", Analysis::None);
    r.finish();
  } else {
    root.fail("scene", "a [scene] table with name and effects is required");
  }

  read_model(root, sc);
  read_generator(root, sc);
  read_box(root, sc);
  read_tubes(root, sc);
  read_groups(root, sc);

  // Sections of effects that are not listed are refused rather than ignored.
  // An effect's section needs the effect (one of them, for a shared section).
  auto section = [&](const char* key) -> const toml::table* {
    const toml::table* t = root.table(key);
    if (!t) return t;
    int owners = 0;
    bool listed = false;
    for (const auto& e : effect_catalog())
      if (e.section == key) ++owners, listed = listed || sc.has(e.name);
    if (owners == 1 && !listed) {
      for (const auto& e : effect_catalog())
        if (e.section == key) root.fail(key, "section given but effect \"" + e.name + "\" is not in scene.effects");
    }
    if (owners > 1) Reader(*t, source, key).require_owners(key, sc);  // shared: each key names its own effect
    return t;
  };
  // With a thermostat the bonds are total by default: the incremental memory drifts away from
  // the geometry under thermal noise (docs/model.md, Thermostat), so an explicit choice of it is
  // refused below.
  bool incremental_given = false;
  if (sc.has("thermostat")) sc.bonds.formulation = BondFormulation::Total;
  if (const toml::table* t = section("bonds")) {
    Reader r(*t, source, "bonds");
    incremental_given = r.has("formulation");
    sc.bonds.formulation = r.choice(*find_effect("bonds")->key("formulation"), sc.bonds.formulation);
    incremental_given = incremental_given && sc.bonds.formulation == BondFormulation::Incremental;
    r.finish();
  }
  if (const toml::table* t = section("vdw")) {
    Reader r(*t, source, "vdw");
    const EffectSchema& e = *find_effect("vdw");
    read_vdw_accuracy(r, sc);
    sc.vdw.skin = r.value(*e.key("skin"), sc.vdw.skin);
    sc.vdw.exclusion = r.value(*e.key("exclusion"), 0);
    sc.vdw.core_switch_D = r.value(*e.key("core_switch_D"), sc.vdw.core_switch_D);
    r.finish();
  }
  // Effects whose sections their schema alone describes.
  for (const auto& e : effect_catalog()) {
    if (!e.read_by_schema || !sc.has(e.name)) continue;
    EffectParams& p = sc.effect_params[e.name];
    const toml::table* t = e.section.empty() ? nullptr : section(e.section.c_str());
    const toml::table empty;
    Reader r(t ? *t : empty, source, e.section);
    for (const auto& k : e.keys) {
      if (k.kind == KeySchema::Kind::Choice)
        p.choices[k.name] = r.choice(k, k.default_text);
      else
        p.numbers[k.name] = r.value(k, k.default_value);
    }
    r.finish();
  }
  if (const toml::table* t = section("precision")) {
    Reader r(*t, source, "precision");
    read_precision(r, sc);
  }
  if (const toml::table* t = section("damping")) {
    Reader r(*t, source, "damping");
    read_damping(r, sc, sc.damping.local_alpha, sc.damping.viscous_rate);
  }
  if (const toml::table* t = section("time")) {
    Reader r(*t, source, "time");
    if (r.has("dt") && r.has("safety")) r.fail("dt", "give either 'dt' or 'safety', not both");
    sc.time.dt = r.quantity("dt", Dimension::Time, 0, 1e-9, 10, "ps");
    if (r.has("dt") && sc.time.dt <= 0) r.fail("dt", "must be > 0");
    sc.time.safety = r.number("safety", sc.time.safety, 0.01, 1.0);
    sc.time.allow_above_critical = r.boolean("allow_above_critical", false);
    sc.time.integrator = r.choice<Integrator>("integrator", Integrator::Leapfrog);
    r.finish();
  }
  read_stages(root, sc);
  if (const toml::table* t = section("output")) {
    Reader r(*t, source, "output");
    sc.output.frame_every = r.integer("frame_every", 0, 0, 10000000000L);
    sc.output.thermo_every = r.integer("thermo_every", 0, 0, 10000000000L);
    sc.output.h5md = r.boolean("h5md", true);
    sc.output.dump = r.boolean("lammps_dump", true);
    sc.output.plots = r.boolean("plots", true);
    sc.output.checkpoint = r.boolean("checkpoint", true);
    sc.output.checkpoint_every = r.integer("checkpoint_every", 0, 0, 10000000000L);
    if (!sc.output.checkpoint && sc.output.checkpoint_every > 0)
      r.fail("checkpoint_every", "given but checkpoint = false");
    sc.output.check_every = r.integer("check_every", 0, 0, 10000000000L);
    sc.output.profile = r.boolean("profile", false);
    sc.output.stress = r.boolean("stress", false);
    r.finish();
  }
  if (const toml::table* t = root.table("bundles")) {  // the bundle analysis' contact rule
    Reader r(*t, source, "bundles");
    if (sc.analysis != Analysis::Bundles)
      r.fail("contact_distance", "[bundles] is read by scene.analysis = \"bundles\" only");
    sc.bundles.contact_distance = r.quantity("contact_distance", Dimension::Length, 0, 1, 1000, "A");
    sc.bundles.min_fraction = r.number("min_fraction", 0.2, 1e-3, 1);
    r.finish();
  }
  root.finish();
  {  // deform_box strains a periodic edge (a generator's box: film x, y; bundle x, y, z)
    std::array<bool, 3> periodic = sc.box.periodic;
    if (sc.generator.type == GeneratorType::Film) periodic = {true, true, false};
    if (sc.generator.type == GeneratorType::Bundle) periodic = {true, true, true};
    for (std::size_t k = 0; k < sc.stages.size(); ++k)
      for (std::size_t i = 0; i < sc.stages[k].actions.size(); ++i) {
        const ActionSpec& a = sc.stages[k].actions[i];
        if (a.type != ActionType::DeformBox) continue;
        if (!periodic[static_cast<int>(a.axis)])
          throw SceneError(source, "stage[" + std::to_string(k) + "].action[" + std::to_string(i) + "].axis",
                           std::string("the box is not periodic along ") + name_of(a.axis) +
                               ": deform_box strains a periodic edge ([box] periodic, or a film or bundle generator)");
        sc.output.stress = true;  // what a strained box is for
      }
  }
  if (sc.has("thermostat")) {  // a bath needs dynamics it can be exact for, and no friction without noise
    if (sc.time.integrator != Integrator::Leapfrog)
      throw SceneError(source, "time.integrator",
                       std::string("the thermostat is written for \"leapfrog\" (its exact velocity step sits "
                                   "between the leapfrog moves), not \"") +
                           name_of(sc.time.integrator) + "\"");
    for (std::size_t k = 0; k < sc.stages.size(); ++k)
      if (sc.stages[k].method == StageMethod::Fire)
        throw SceneError(source, "stage[" + std::to_string(k) + "].method",
                         "a \"fire\" stage minimises the energy, where a temperature has no meaning: relax in a "
                         "scene without the thermostat, or use a stage at temperature 0 K");
    if (incremental_given)
      throw SceneError(source, "bonds.formulation",
                       "\"incremental\" bonds drift under a thermostat: their memory, integrated from the noisy "
                       "relative motion, walks away from the geometry (a chain's bond-length variance reached twice "
                       "its equipartition value in 80 000 steps at 300 K); use \"total\" (the default with the "
                       "thermostat)");
    const bool damped = sc.has("local_damping") || sc.has("viscous_damping");
    if (damped && sc.effect_params.at("thermostat").choice("allow_damping") != "yes")
      throw SceneError(source, "scene.effects",
                       "the thermostat with local or viscous damping: their friction has no matching noise, so the "
                       "temperature comes out below the bath's; set thermostat.allow_damping = \"yes\" to run it "
                       "anyway");
  }
  for (std::size_t k = 0; k < sc.tubes.size(); ++k) {  // a tube closed through the box: along a periodic axis
    const TubeSpec& t = sc.tubes[k];
    if (!t.periodic) continue;
    const std::string key = "tube[" + std::to_string(k) + "].periodic";
    int axis = -1;
    for (int a = 0; a < 3; ++a)
      if (std::fabs(std::fabs(t.direction[a]) - 1.0) < 1e-12) axis = a;
    if (axis < 0) throw SceneError(source, key, "a tube closed through the box needs a direction along x, y or z");
    if (t.elements < 3)  // two elements would be half a box apart: no minimum image
      throw SceneError(source, "tube[" + std::to_string(k) + "].elements",
                       "a tube closed through the box needs at least 3 elements, got " + std::to_string(t.elements));
    if (!sc.box.given || !sc.box.periodic[axis])
      throw SceneError(source, key,
                       std::string("a tube closed through the box needs a [box] periodic along ") + "xyz"[axis]);
  }
  if (sc.output.stress && !sc.box.given && sc.generator.type == GeneratorType::None)
    throw SceneError(source, "output.stress", "needs a [box]: the stress is the virial over the box's volume");
  check_scene_name(source, sc.name);
  check_coincident_tubes(sc, check_tube_parameters(sc));
  check_kinematic_conflicts(sc);
  // host analyses and the bend drive measure unwrapped, named tubes
  if ((sc.box.any_periodic() || sc.generator.type != GeneratorType::None) && sc.analysis != Analysis::None &&
      sc.analysis != Analysis::Bundles)
    throw SceneError(source, "scene.analysis",
                     "\"" + std::string(name_of(sc.analysis)) +
                         "\" needs named tubes in an open box; use \"none\" with a periodic box or a generator");
  if (sc.box.any_periodic())
    for (std::size_t k = 0; k < sc.stages.size(); ++k)
      for (std::size_t i = 0; i < sc.stages[k].actions.size(); ++i)
        if (sc.stages[k].actions[i].type == ActionType::BendLoop)
          throw SceneError(source, "stage[" + std::to_string(k) + "].action[" + std::to_string(i) + "].type",
                           "bend_loop needs an open box (no [box] periodic)");
  if (sc.has("vdw") && sc.tubes.size() > 1) {
    const TubeSpec& t0 = sc.tubes[0];
    for (std::size_t k = 1; k < sc.tubes.size(); ++k) {
      const TubeSpec& t = sc.tubes[k];
      // name the key in which this tube differs from the first
      const char* what = t.preset != t0.preset                         ? (t.preset.empty() ? "walls" : "preset")
                         : t.walls != t0.walls                         ? "walls"
                         : t.cells_per_element != t0.cells_per_element ? "cells_per_element"
                                                                       : nullptr;
      if (what)
        throw SceneError(source, "tube[" + std::to_string(k) + "]." + what,
                         "differs from tube[0] (\"" + t0.name +
                             "\"): vdW between different tube types is not supported "
                             "yet; with the \"vdw\" effect all tubes must share preset/walls/cells_per_element");
    }
  }
  return sc;
}

namespace {
std::string os_reason(int err) { return std::strerror(err); }
}  // namespace

// A scene file is read only when it is a regular file of bounded size: a
// folder, a device (/dev/zero) or a FIFO would otherwise block or be read
// without end. The checks are made with stat first (for a message naming the
// cause), then again on the opened descriptor, which is what is read.
Scene load_scene_file(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string limit = std::to_string(kMaxSceneFileBytes >> 20) + " MiB";
  auto check_kind = [&](const struct stat& st) {
    if (S_ISDIR(st.st_mode)) throw SceneError(path, "file", "is a folder, not a scene file");
    if (!S_ISREG(st.st_mode))
      throw SceneError(path, "file",
                       std::string("is not a regular file (it is a ") +
                           (S_ISFIFO(st.st_mode)                         ? "FIFO"
                            : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "device"
                            : S_ISSOCK(st.st_mode)                       ? "socket"
                                                                         : "special file") +
                           "); a scene file must be a regular file");
    if (static_cast<std::uintmax_t>(st.st_size) > kMaxSceneFileBytes)
      throw SceneError(path, "file",
                       "is " + std::to_string(static_cast<std::uintmax_t>(st.st_size)) +
                           " bytes; a scene file may be at most " + limit);
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    const std::string why = err == ENOENT    ? "does not exist"
                            : err == ENOTDIR ? "cannot be reached: a part of the path is not a folder"
                            : err == EACCES  ? "cannot be reached: no permission to search a folder of the path"
                                             : "cannot be examined";
    throw SceneError(path, "file", "cannot open the scene file: it " + why + " (" + os_reason(err) + ")");
  }
  check_kind(st);
  // O_NONBLOCK: should the path have become a FIFO since the stat, opening it
  // does not wait for a writer; the fstat below then refuses it
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw SceneError(path, "file",
                     std::string("cannot open the scene file: ") +
                         (err == EACCES ? "it is not readable (permission denied)" : "open failed") + " (" +
                         os_reason(err) + ")");
  }
  std::string text;
  try {
    if (::fstat(fd, &st) != 0)
      throw SceneError(path, "file", "cannot examine the opened file (" + os_reason(errno) + ")");
    check_kind(st);
    // read at most one byte over the limit: a file that grew is still refused
    char buf[65536];
    while (text.size() <= kMaxSceneFileBytes) {
      const ssize_t got = ::read(fd, buf, sizeof buf);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw SceneError(path, "file", "cannot read the scene file (" + os_reason(errno) + ")");
      if (got == 0) break;
      text.append(buf, static_cast<std::size_t>(got));
    }
    if (text.size() > kMaxSceneFileBytes)
      throw SceneError(path, "file",
                       "grew beyond " + limit + " while being read; a scene file may be at most " + limit);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  return parse_scene(text, path, overrides);
}

}  // namespace cntdem
