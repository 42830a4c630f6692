#pragma once
// A scene: the tubes, the effects to simulate, the loads and the run protocol,
// as read (and fully validated) from a TOML scene file. All values are in
// internal units (A, ps, eV, amu).
#include <array>
#include <cstdint>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "scene/scene_types.hpp"

namespace cntdem {

// An error in a scene file, naming the file and the key.
class SceneError : public std::runtime_error {
 public:
  SceneError(const std::string& file, const std::string& key, const std::string& what)
      : std::runtime_error(file + ": '" + key + "': " + what) {}
};

using Vector3 = std::array<double, 3>;

struct TubeSpec {
  std::string name;
  std::string preset;                      // e.g. "paper-mwcnt"; empty when walls are given
  std::vector<std::pair<int, int>> walls;  // chiralities (n,m), inner to outer
  int cells_per_element = 2;
  std::string moduli = "shell";  // for walls: "shell"
  int elements = 0;
  Vector3 center{0, 0, 0};     // A
  Vector3 direction{1, 0, 0};  // unit vector
  // The tube closes through the periodic box: its last element bonds to its first across the
  // edge its direction (an axis) points along, so it spans the box and carries a strained box's load.
  bool periodic = false;
};

struct GroupSpec {
  std::string name;
  int tube = 0;             // index into Scene::tubes
  int first = 0, last = 0;  // element indices within the tube, inclusive, resolved (>= 0)
};

struct ActionSpec {
  ActionType type = ActionType::Fix;  // what it does: kActionTypes (scene_types.hpp)
  std::string group;                  // for group actions
  Vector3 value{0, 0, 0};             // velocity A/ps, angular velocity rad/ps, force eV/A, moment eV
  DofSet dofs = DofSet::All;          // fix: the DOFs it holds
  Ramp ramp = Ramp::None;             // over the stage
  int tube = -1;                      // bend_loop: tube index
  double overlap = 0;                 // bend_loop: overlap length of the ends at the end of the stage, A
  double layer_gap = 0;               // bend_loop: centre distance of the overlapping ends, A
  Axis axis = Axis::X;                // deform_box: the box edge it strains
  double strain = 0;                  // deform_box: engineering strain reached at the stage's end (0: by rate)
  double strain_rate = 0;             // deform_box: 1/ps, d(L/L_start)/dt (0: by strain)
  BoxRemap remap = BoxRemap::Affine;  // deform_box: positions follow the box, or stay
};

// The DOFs an action sets (kDof* bits): a fix by its dofs, the others by their type.
inline int held_dofs(const ActionSpec& a) {
  return a.type == ActionType::Fix ? dof_mask(a.dofs) : action_info(a.type).held_dofs;
}

struct StageSpec {
  std::string name;
  long steps = 0;  // maximum number of steps
  double until_max_force =
      0;               // stop early when the max residual force (eV/A; a torque M counts as M/R) drops below; 0 = never
  long min_steps = 0;  // never stop early before this many steps
  double local_alpha = -1;   // damping for this stage; < 0 = the scene's [damping]
  double viscous_rate = -1;  // 1/ps; < 0 = the scene's [damping]
  // [stage.thermostat]: the bath's temperature over the stage, K, linear from temperature to
  // temperature_end; < 0 = the scene's [thermostat] temperature (temperature_end: = temperature)
  double temperature = -1, temperature_end = -1;
  std::vector<ActionSpec> actions;
  // How the stage advances: dynamics (the scene's integrator, with damping)
  // or fire (FIRE energy minimisation with rotations; no damping).
  StageMethod method = StageMethod::Dynamics;
  struct Fire {           // [stage.fire]; steps as fractions of the critical step
    double dt_start = 0;  // 0 = the scene's dt (at most dt_max)
    double dt_max = 0.5;
    double dt_min = 0.02;
    double alpha_start = 0.25;
    double f_alpha = 0.99;
    double f_inc = 1.1;
    double f_dec = 0.5;
    int n_delay = 5;
  } fire;
};

// [box]: the simulation box. Along periodic directions pair displacements
// (bonds, vdW, neighbour search) take the minimum image and positions are
// folded into [lo, hi); along the others the box only labels the outputs.
struct BoxSpec {
  bool given = false;
  Vector3 lo{0, 0, 0}, hi{0, 0, 0};                   // A
  std::array<bool, 3> periodic{false, false, false};  // x, y, z
  bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }
};

// [generator]: tubes made by a seeded generator (src/system/generators.cpp)
// instead of [[tube]] entries; it also sets the box.
struct GeneratorSpec {
  GeneratorType type = GeneratorType::None;
  long elements = 0;  // target element count
  unsigned long long seed = 1;
  TubeSpec tube;               // preset / walls / cells_per_element of every tube
  int tube_elements = 0;       // elements per tube
  int layers = 0;              // film: number of layers
  double coverage = 0;         // film: area fraction of each layer covered by strips of width L0
  double volume_fraction = 0;  // agglomerate: tube volume (pi r^2 T per element) / sphere volume
};

// The values of an effect's section as its schema defines them (src/effects/):
// read generically for effects that keep no typed fields of their own here.
struct EffectParams {
  std::map<std::string, double> numbers;       // Number and Quantity keys, in internal units
  std::map<std::string, std::string> choices;  // Choice keys
  double number(const std::string& key) const { return numbers.at(key); }
  const std::string& choice(const std::string& key) const { return choices.at(key); }
};

struct Scene {
  std::string source;  // file path, or "<built-in>" name
  std::string text;    // the scene file text, stored in the outputs
  std::string name, description;
  std::set<std::string> effects;  // bonds, vdw, local_damping, viscous_damping
  std::vector<TubeSpec> tubes;
  std::vector<GroupSpec> groups;
  std::vector<StageSpec> stages;

  // [model] preset: where the accuracy knobs' defaults come from. A scene file
  // without it gets "recommended" (src/scene/model_presets.hpp); a Scene built
  // in code keeps the paper's values below.
  std::string model = "paper";
  struct Bonds {
    BondFormulation formulation = BondFormulation::Incremental;
  } bonds;
  struct Vdw {
    VdwRule rule = VdwRule::Nearest;     // nearest (paper) | multi (multiple-neighbour, offset-independent)
    VdwEnergy energy = VdwEnergy::Eq1;   // eq1 (paper) | eq2 (exact surface integral, tabulated)
    VdwCutoff cutoff = VdwCutoff::Hard;  // hard (paper) | tapered (C2 switch over taper_width)
    double taper_width = 0;              // A; 0 = default (20% of the cutoff)
    double skin = 10.0;                  // A
    double exclusion = 0;                // A of chain arc; 0 = default (2 x cutoff)
    double core_switch_D = 0.25;         // D below which the law continues linearly (constant force)
  } vdw;
  // [precision]: the scalar of the force laws (kernels/force_precision.hpp).
  struct Precision {
    ForcePrecision forces =
        ForcePrecision::Double;  // double (paper baseline) | mixed (laws in float, state and sums double)
  } precision;
  struct Damping {
    double local_alpha = 0.7;  // PFC default
    double viscous_rate = 0;   // 1/ps
  } damping;
  struct Time {
    double dt = 0;  // ps; 0 = safety x critical step
    double safety = 0.5;
    bool allow_above_critical = false;
    Integrator integrator = Integrator::Leapfrog;
  } time;
  struct Output {
    long frame_every = 0;   // 0 = about 40 frames over the run
    long thermo_every = 0;  // 0 = about 200 lines over the run
    bool h5md = true, dump = true, plots = true;
    bool checkpoint = true;     // checkpoint.h5: periodically and on failure
    long checkpoint_every = 0;  // steps; 0 = about 10 over the run
    long check_every = 0;  // steps between health checks (NaN trap, guard, stop criteria); 0 = min(thermo_every, 100)
    bool profile = false;  // per-kernel times in run.json (fences each kernel group)
    bool stress = false;   // the virial stress tensor in thermo.log, H5MD observables, run.json (needs a box)
  } output;
  Analysis analysis = Analysis::None;
  struct Bundles {                // [bundles], for analysis = "bundles" (src/analysis/bundle_analysis.hpp)
    double contact_distance = 0;  // A; 0 = 1.1 L0 of the first tube type
    double min_fraction = 0.2;
  } bundles;
  BoxSpec box;
  GeneratorSpec generator;
  std::vector<std::string> overrides;  // --set key=value, in order, as given
  // Sections of effects read by their schema (every key present, defaults filled in).
  std::map<std::string, EffectParams> effect_params;

  bool has(const std::string& effect) const { return effects.count(effect) > 0; }
  int tube_index(const std::string& name) const;
  const GroupSpec* group(const std::string& name) const;
};

// Reads and validates a scene. `source` names the file in error messages.
// `overrides` ("section.key=value", e.g. "generator.elements=100000" or
// "stage[0].steps=500") replace or add values in the TOML before validation;
// a value that is not TOML (5 A) is taken as a string. An override is one
// line holding one value: control characters (a newline) are refused.
Scene parse_scene(const std::string& text, const std::string& source, const std::vector<std::string>& overrides = {});

// The largest scene file read (far beyond any real scene; generator scenes are
// a few lines).
constexpr std::uintmax_t kMaxSceneFileBytes = std::uintmax_t{64} << 20;

// Reads a scene file: it must be a regular file (not a folder, device or FIFO)
// of at most kMaxSceneFileBytes; otherwise, or when it cannot be opened, a
// SceneError says why (missing, a folder, not readable, too large).
Scene load_scene_file(const std::string& path, const std::vector<std::string>& overrides = {});
// The paper's ring (configs/ring.toml, compiled in).
Scene builtin_ring_scene(const std::vector<std::string>& overrides = {});

}  // namespace cntdem
