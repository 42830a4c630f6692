// Fuzz-style robustness test of scene input: random and mutated scene files
// (mutations of configs/*.toml: deleted, duplicated and swapped lines and
// values, random bytes, truncation, huge numbers, NaN/inf literals, negative
// values, wrong units, duplicated sections) go through the parser, the scene
// checks and the system build; those that are accepted run a few steps of
// every stage. Each case must end in a clean success or a SceneError (a
// clear message naming the file and key), never another exception, a crash
// or a hang (each case under 5 s). Deterministic (fixed seed); about 180 cases.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

std::vector<std::string> lines_of(const std::string& t) {
  std::vector<std::string> out;
  std::istringstream in(t);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
std::string join(const std::vector<std::string>& v) {
  std::string o;
  for (const auto& l : v) o += l + "\n";
  return o;
}
bool is_key_line(const std::string& l) {
  const auto eq = l.find('=');
  return eq != std::string::npos && l.find('#') > eq && l.find('[') != 0;
}

const char* kValues[] = {"1e308",
                         "-1e308",
                         "1e400",
                         "9223372036854775807",
                         "-9223372036854775808",
                         "99999999999999999999",
                         "nan",
                         "inf",
                         "-inf",
                         "-1",
                         "0",
                         "-0.0",
                         "1",
                         "2",
                         "1e-300",
                         "\"\"",
                         "[]",
                         "{}",
                         "true",
                         "false",
                         "\"nan A\"",
                         "\"inf fs\"",
                         "\"1e999 A\"",
                         "\"-5 fs\"",
                         "\"0 fs\"",
                         "\"1e-300 ps\"",
                         "\"-0.0 A\"",
                         "\"1e7 nm\"",
                         "\"3\"",
                         "\"10 furlong\"",
                         "[\"0 A\", \"0 A\"]",
                         "[nan, nan, nan]",
                         "[1e308, 1e308, 1e308]",
                         "[[5,5],[5,5]]",
                         "[[0,0]]",
                         "[[200,200],[199,0]]",
                         "\"paper-mwcnt\"",
                         "\"ring\"",
                         "\"bend_loop\"",
                         "[\"bonds\", \"vdw\", \"vdw\"]",
                         "100000000",
                         "\"-1 eV/A\"",
                         "\"1e30 eV/A\""};
const char* kUnits[] = {"A",   "nm",     "fs",   "ps", "ns", "eV/A", "nN", "A/ps",
                        "m/s", "rad/ps", "1/ps", "eV", "",   "K",    "kg"};

class Mutator {
 public:
  explicit Mutator(unsigned seed) : rng_(seed) {}
  std::size_t pick(std::size_t n) { return n ? std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_) : 0; }

  std::string mutate(const std::string& text) {
    std::vector<std::string> l = lines_of(text);
    if (l.empty()) return text;
    switch (pick(10)) {
      case 0: l.erase(l.begin() + pick(l.size())); break;  // delete a line
      case 1: {
        const std::size_t i = pick(l.size());
        l.insert(l.begin() + i, l[i]);
        break;
      }          // duplicate a line
      case 2: {  // swap the values of two keys
        std::vector<std::size_t> keys;
        for (std::size_t i = 0; i < l.size(); ++i)
          if (is_key_line(l[i])) keys.push_back(i);
        if (keys.size() < 2) break;
        std::string& a = l[keys[pick(keys.size())]];
        std::string& b = l[keys[pick(keys.size())]];
        const std::string va = a.substr(a.find('=')), vb = b.substr(b.find('='));
        a = a.substr(0, a.find('=')) + vb;
        b = b.substr(0, b.find('=')) + va;
        break;
      }
      case 3:
      case 4: {  // replace a value
        std::vector<std::size_t> keys;
        for (std::size_t i = 0; i < l.size(); ++i)
          if (is_key_line(l[i])) keys.push_back(i);
        if (keys.empty()) break;
        std::string& a = l[keys[pick(keys.size())]];
        a = a.substr(0, a.find('=') + 1) + " " + kValues[pick(sizeof kValues / sizeof *kValues)];
        break;
      }
      case 5: {  // negate or scale a number
        const std::size_t i = pick(l.size());
        const auto d = l[i].find_first_of("0123456789");
        if (d != std::string::npos) l[i].insert(d, pick(2) ? "-" : "1e20");
        break;
      }
      case 6: {  // random bytes
        std::string t = join(l);
        const std::size_t at = pick(t.size() + 1), n = 1 + pick(8);
        std::string junk;
        for (std::size_t k = 0; k < n; ++k) junk += static_cast<char>(pick(256));
        return t.insert(at, junk);
      }
      case 7: return join(l).substr(0, pick(text.size()));  // truncated
      case 8: {  // duplicate a section (header and the lines up to the next one)
        std::vector<std::size_t> heads;
        for (std::size_t i = 0; i < l.size(); ++i)
          if (!l[i].empty() && l[i].find('[') != std::string::npos && l[i].find('=') == std::string::npos)
            heads.push_back(i);
        if (heads.empty()) break;
        const std::size_t h = heads[pick(heads.size())];
        std::size_t e = h + 1;
        while (e < l.size() && !(l[e].find('[') != std::string::npos && l[e].find('=') == std::string::npos)) ++e;
        std::vector<std::string> block(l.begin() + h, l.begin() + e);
        l.insert(l.end(), block.begin(), block.end());
        break;
      }
      case 9: {  // another unit
        const std::size_t i = pick(l.size());
        const auto q = l[i].find(" A\"");
        const auto q2 = q == std::string::npos ? l[i].find("\"") : q;
        if (q2 != std::string::npos && l[i].find('"', q2 + 1) != std::string::npos) {
          const auto end = l[i].find('"', q2 + 1);
          const auto sp = l[i].rfind(' ', end);
          if (sp != std::string::npos && sp > q2)
            l[i] = l[i].substr(0, sp + 1) + kUnits[pick(sizeof kUnits / sizeof *kUnits)] + l[i].substr(end);
        }
        break;
      }
    }
    return join(l);
  }

  std::string random_text(std::size_t n) {
    static const std::string alphabet = "[]=\"#.,-+_ \n\tabcdefghijklmnopqrstuvwxyz0123456789AeEnN";
    std::string t;
    for (std::size_t k = 0; k < n; ++k) t += pick(8) ? alphabet[pick(alphabet.size())] : static_cast<char>(pick(256));
    return t;
  }

 private:
  std::mt19937 rng_;
};

enum class Outcome { Accepted, SceneError };

// Serial when compiled in: hundreds of tiny runs, where threads only add overhead.
#if defined(KOKKOS_ENABLE_SERIAL)
using FuzzSpace = Kokkos::Serial;
#else
using FuzzSpace = Kokkos::DefaultHostExecutionSpace;
#endif

// Parse, check, build and (small systems) run a few steps of every stage.
Outcome exercise(const std::string& text, const std::string& name) {
  Scene sc;
  try {
    sc = parse_scene(text, name);
    long total = 0;
    for (const auto& t : sc.tubes) total += t.elements;
    if (sc.generator.type != GeneratorType::None) total += sc.generator.elements;
    if (total > 20000) return Outcome::Accepted;  // valid but too big for a unit test (not run)
    const HostSystem h = build_system(sc);
    Simulation<FuzzSpace> sim(sc, h);
    sim.validate_protocol();
    for (const auto& st : sc.stages) {
      sim.begin_stage(st);
      for (int k = 0; k < 3; ++k) sim.step();
    }
    sim.compute_forces();
    sim.thermo();
  } catch (const SceneError& e) {
    // a clear message: names the file and a key
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(name + ": '", 0), 0u) << msg;
    return Outcome::SceneError;
  }
  return Outcome::Accepted;
}

}  // namespace

TEST(FuzzScene, MutatedAndRandomScenesFailCleanly) {
  std::vector<std::pair<std::string, std::string>> seeds;
  for (const auto& f : std::filesystem::directory_iterator(CNTDEM_CONFIGS_DIR))
    if (f.path().extension() == ".toml") {
      std::ifstream in(f.path());
      std::stringstream ss;
      ss << in.rdbuf();
      seeds.emplace_back(f.path().filename().string(), ss.str());
    }
  std::sort(seeds.begin(), seeds.end());  // directory order is not deterministic
  ASSERT_GE(seeds.size(), 5u);
  Mutator m(20240611u);
  int accepted = 0, refused = 0, cases = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto one = [&](const std::string& text, const std::string& name) {
    const auto a = std::chrono::steady_clock::now();
    Outcome o = Outcome::SceneError;
    try {
      o = exercise(text, name);
    } catch (const std::exception& e) {
      ADD_FAILURE() << name << ": " << typeid(e).name() << ": " << e.what() << "\n--- scene ---\n" << text;
    }
    (o == Outcome::Accepted ? accepted : refused)++;
    ++cases;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    EXPECT_LT(s, 5.0) << name << " took " << s << " s\n--- scene ---\n" << text;
  };
  // about 150 mutated scenes however many configs there are: bounded time
  // (~4 s of one core; accepted scenes build and run, refused ones are cheap)
  const int rounds = std::max<int>(1, static_cast<int>(150 / seeds.size()));
  for (int round = 0; round < rounds; ++round)
    for (const auto& [file, text] : seeds) {
      std::string t = m.mutate(text);
      for (std::size_t extra = m.pick(3); extra > 0; --extra) t = m.mutate(t);  // up to three mutations
      one(t, "fuzz-" + std::to_string(cases) + "-" + file);
    }
  for (int k = 0; k < 30; ++k) one(m.random_text(1 + m.pick(400)), "random-" + std::to_string(k));
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d cases in %.1f s: %d accepted, %d refused with a SceneError\n", cases, total, accepted, refused);
  EXPECT_GE(cases, 150);
  EXPECT_GT(accepted, 10);  // the mutations are not all fatal: valid variants ran
  EXPECT_GT(refused, 80);
}
