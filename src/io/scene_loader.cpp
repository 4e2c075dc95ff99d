// Scene files: YAML schema, loader, writer and command-line overrides.
//
// One table (fields()) lists every key of the schema with a reference to its Scene field,
// what is allowed and its unit; the loader, the writer and apply_override all walk it.
// This file checks structure and types; validate() (src/core/scene.cpp) checks ranges.
#include "vibrobed/io/scene_loader.hpp"

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <variant>

namespace vibrobed {
namespace {

/// Scene files are small; anything bigger is not a scene (and could exhaust the parser).
constexpr std::size_t kMaxSceneBytes = std::size_t{1} << 20;

// ---------------------------------------------------------------------------------------
// The schema

template <typename T>
using Ref = T& (*)(Scene&);

using FieldRef = std::variant<Ref<double>, Ref<int>, Ref<std::uint64_t>, Ref<bool>,
                              Ref<std::string>, Ref<RestitutionModel>, Ref<CollapseModel>>;

struct Field {
  std::string key;      ///< dotted YAML key
  FieldRef ref;         ///< the Scene field
  std::string allowed;  ///< what is allowed, for error messages
  std::string doc;      ///< meaning and unit, for scene_to_yaml comments
};

// A captureless lambda returning a reference to one Scene field.
#define VIBROBED_FIELD(type, member) \
  static_cast<Ref<type>>([](Scene& s) -> type& { return s.member; })

std::vector<Field> make_fields() {
  std::vector<Field> f = {
      {"name", VIBROBED_FIELD(std::string, name), "a non-empty string", "scene name"},
      {"container.width_d0", VIBROBED_FIELD(double, width_d0), "a finite number in [3, 100000]",
       "W / d0 [-]"},
      {"container.periodic_x", VIBROBED_FIELD(bool, periodic_x), "true or false",
       "true: periodic in x; false: fixed side walls"},
      {"container.ceiling_d0", VIBROBED_FIELD(double, ceiling_d0),
       "a finite number in (0, 100000], above the initial lattice",
       "ceiling height above the mean floor / d0 [-]"},
      {"vibration.frequency_hz", VIBROBED_FIELD(double, frequency_hz), "a finite number in [1, 500]",
       "f [Hz]"},
      {"vibration.gamma", VIBROBED_FIELD(double, gamma), "a finite number in [0, 20]",
       "Gamma = A (2 pi f)^2 / g [-]"},
      {"vibration.gravity_mps2", VIBROBED_FIELD(double, gravity_mps2), "a finite number in [0, 100]",
       "g [m/s^2]"},
      {"granule.count", VIBROBED_FIELD(int, num_granules), "an integer in [1, 100000]",
       "N, number of granules [-]"},
      {"granule.diameter_m", VIBROBED_FIELD(double, granule_diameter_m), "a finite number in [1e-06, 1]",
       "d0 [m]"},
      {"granule.mass_kg", VIBROBED_FIELD(double, granule_mass_kg), "a finite number in [1e-12, 1000]",
       "m0 [kg]"},
      {"granule.inertia_factor", VIBROBED_FIELD(double, inertia_factor),
       "a finite number in (0, 1]", "q in I = q m a^2 [-]"},
      {"initial.lattice_spacing_d0", VIBROBED_FIELD(double, lattice_spacing_d0),
       "a finite number > 1", "square lattice spacing / d0 [-]"},
      {"initial.speed_mps", VIBROBED_FIELD(double, initial_speed_mps), "a finite number >= 0",
       "velocity components uniform in [-speed, speed] [m/s]"},
      {"initial.seed", VIBROBED_FIELD(std::uint64_t, seed),
       "an integer in [0, 18446744073709551615]", "random seed [-]"},
  };
  const auto contact = [&f](const std::string& map, Ref<double> mu, Ref<double> beta0,
                            Ref<double> e0) {
    f.push_back({"contact." + map + ".mu", mu, "a finite number in [0, 2]", "Coulomb friction [-]"});
    f.push_back({"contact." + map + ".beta0", beta0, "a finite number in [-1, 1]",
                 "maximum tangential restitution [-]"});
    f.push_back({"contact." + map + ".e0", e0,
                 "a finite number in [0, 1]",
                 "e(v) = 1 - e0 (v/v0)^0.2 [-]"});
  };
  contact("granule_granule", VIBROBED_FIELD(double, granule_granule.mu),
          VIBROBED_FIELD(double, granule_granule.beta0),
          VIBROBED_FIELD(double, granule_granule.e0));
  contact("granule_wall", VIBROBED_FIELD(double, granule_wall.mu),
          VIBROBED_FIELD(double, granule_wall.beta0), VIBROBED_FIELD(double, granule_wall.e0));
  contact("intruder_granule", VIBROBED_FIELD(double, intruder_granule.mu),
          VIBROBED_FIELD(double, intruder_granule.beta0),
          VIBROBED_FIELD(double, intruder_granule.e0));
  contact("intruder_wall", VIBROBED_FIELD(double, intruder_wall.mu),
          VIBROBED_FIELD(double, intruder_wall.beta0), VIBROBED_FIELD(double, intruder_wall.e0));
  const std::vector<Field> rest = {
      {"contact.v0_mps", VIBROBED_FIELD(double, v0_mps), "a finite number > 0",
       "v0 of Eq. 5 [m/s]"},
      {"contact.restitution", VIBROBED_FIELD(RestitutionModel, restitution),
       "velocity_dependent or constant", "normal restitution model"},
      {"collapse.model", VIBROBED_FIELD(CollapseModel, collapse), "vcrit or tc",
       "inelastic-collapse remedy"},
      {"collapse.v_crit_mps", VIBROBED_FIELD(double, v_crit_mps), "a finite number >= 0",
       "e = 1 below this normal impact speed [m/s]"},
      {"collapse.tc_s", VIBROBED_FIELD(double, tc_s), "a finite number >= 0, > 0 with model tc",
       "TC model contact duration [s]"},
      {"collapse.v_rebound_mps", VIBROBED_FIELD(double, v_rebound_mps), "a finite number in [0, 1]",
       "minimum normal rebound speed, 0: off [m/s]"},
      {"intruder.enabled", VIBROBED_FIELD(bool, intruder.enabled), "true or false",
       "insert an intruder"},
      {"intruder.insert_time_s", VIBROBED_FIELD(double, intruder.insert_time_s),
       "a finite number >= 0", "t0, insertion time [s]"},
      {"intruder.diameter_ratio", VIBROBED_FIELD(double, intruder.diameter_ratio),
       "a finite number in [0.1, 100000] that fits the box", "d_I / d0 [-]"},
      {"intruder.mass_ratio", VIBROBED_FIELD(double, intruder.mass_ratio), "a finite number in [0.001, 10000]",
       "m_I / m0 [-]"},
      {"intruder.height_d0", VIBROBED_FIELD(double, intruder.height_d0),
       "a finite number > 0, between floor and ceiling",
       "centre height above the mean floor / d0 [-]"},
      {"run.duration_s", VIBROBED_FIELD(double, duration_s), "a finite number > 0",
       "run length [s]"},
      {"numerics.floor_tolerance_m", VIBROBED_FIELD(double, floor_tolerance_m),
       "a finite number in (0, 1e-06]", "floor contact gap tolerance [m]"},
      {"numerics.max_events_per_disk_per_ms", VIBROBED_FIELD(double, max_events_per_disk_per_ms),
       "a finite number in [1, 1e+09]",
       "collapse watchdog [events of one disk within 1 ms of sim time]"},
      {"output.intruder_rate_hz", VIBROBED_FIELD(double, intruder_rate_hz),
       "a finite number in (0, 1000000]", "~intruder/state rate [Hz of sim time]"},
      {"output.bed_state_rate_hz", VIBROBED_FIELD(double, bed_state_rate_hz),
       "a finite number in (0, 1000000]", "~bed_state rate [Hz of sim time]"},
  };
  f.insert(f.end(), rest.begin(), rest.end());
  return f;
}

#undef VIBROBED_FIELD

const std::vector<Field>& fields() {
  static const std::vector<Field> table = make_fields();
  return table;
}

/// Every proper prefix of a key is a section: "contact", "contact.granule_granule", ...
const std::set<std::string>& sections() {
  static const std::set<std::string> table = [] {
    std::set<std::string> s;
    for (const Field& f : fields()) {
      for (std::size_t dot = f.key.find('.'); dot != std::string::npos;
           dot = f.key.find('.', dot + 1)) {
        s.insert(f.key.substr(0, dot));
      }
    }
    return s;
  }();
  return table;
}

const Field* find_field(const std::string& key) {
  for (const Field& f : fields()) {
    if (f.key == key) return &f;
  }
  return nullptr;
}

bool is_section(const std::string& key) {
  return sections().count(key) > 0;
}

bool starts_with(const std::string& s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.compare(0, prefix.size(), prefix) == 0;
}

/// The names allowed directly inside `section` ("" = top level), in schema order.
std::vector<std::string> children(const std::string& section) {
  std::vector<std::string> out;
  const std::string prefix = section.empty() ? "" : section + ".";
  for (const Field& f : fields()) {
    if (!starts_with(f.key, prefix)) continue;
    const std::string rest = f.key.substr(prefix.size());
    const std::string child = rest.substr(0, rest.find('.'));
    if (std::find(out.begin(), out.end(), child) == out.end()) out.push_back(child);
  }
  return out;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

std::string leaf(const std::string& key) {
  return key.substr(key.rfind('.') + 1);
}

std::string parent(const std::string& key) {
  const std::size_t dot = key.rfind('.');
  return dot == std::string::npos ? "" : key.substr(0, dot);
}

// ---------------------------------------------------------------------------------------
// Messages

/// One line: control characters escaped.
std::string one_line(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out += ch;
    }
  }
  return out;
}

/// A value from the input, quoted and shortened, for a message.
std::string show(const std::string& text) {
  constexpr std::size_t kMax = 40;
  if (text.size() <= kMax) return "\"" + text + "\"";
  return "\"" + text.substr(0, kMax) + "...\"";
}

std::string kind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "a scalar";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Undefined:
      break;
  }
  return "an undefined node";
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// The schema key (or section) `key` was most likely meant to be, or "".
std::string suggestion(const std::string& key) {
  if (key.size() > 100) return "";
  std::vector<std::string> names;
  for (const Field& f : fields()) names.push_back(f.key);
  names.insert(names.end(), sections().begin(), sections().end());

  // Score in half edits: a typo costs 2, the right name in the wrong section costs 1.
  const std::string name = leaf(key);
  std::string best;
  std::size_t best_score = 2 * std::max<std::size_t>(2, name.size() / 3) + 1;
  for (const std::string& candidate : names) {
    const std::size_t wrong_place = parent(candidate) == parent(key) ? 0 : 1;
    const std::size_t score = std::min(2 * edit_distance(key, candidate),
                                       2 * edit_distance(name, leaf(candidate)) + wrong_place);
    if (score < best_score) {
      best_score = score;
      best = candidate;
    }
  }
  return best;
}

// ---------------------------------------------------------------------------------------
// Values from text

/// A scalar from the YAML file or the command line. `plain`: untagged and unquoted (or
/// tagged !!int, !!float, !!bool), so it may be a number or a boolean; quoted scalars are
/// strings.
struct Scalar {
  std::string text;
  bool plain = true;
};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_non_finite_word(const std::string& text) {
  std::string t = lower(text);
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t = t.substr(1);
  if (!t.empty() && t[0] == '.') t = t.substr(1);
  return t == "nan" || t == "inf" || t == "infinity";
}

/// Strips one leading '+' (YAML allows it, std::from_chars does not).
std::string_view without_plus(const std::string& text) {
  std::string_view t = text;
  if (t.size() > 1 && t[0] == '+' && t[1] != '-' && t[1] != '+') t.remove_prefix(1);
  return t;
}

std::string parse(const Scalar& v, double& out) {
  if (!v.plain) return "expected a number, got the string " + show(v.text);
  if (v.text.empty()) return "missing value";
  if (is_non_finite_word(v.text)) return v.text + " is not a finite number";
  const std::string_view t = without_plus(v.text);
  double value = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec == std::errc::result_out_of_range) {
    return v.text + " is out of the range of a double (about 1e-308 to 1e308)";
  }
  if (ec != std::errc() || end != t.data() + t.size()) {
    return "expected a number, got " + show(v.text);
  }
  if (!std::isfinite(value)) return v.text + " is not a finite number";
  out = value;
  return "";
}

template <typename Int>
std::string parse_integer(const Scalar& v, Int& out) {
  if (!v.plain) return "expected an integer, got the string " + show(v.text);
  if (v.text.empty()) return "missing value";
  const std::string_view t = without_plus(v.text);
  Int value = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec == std::errc::result_out_of_range) {
    return fmt::format("{} is out of range [{}, {}]", v.text, std::numeric_limits<Int>::min(),
                       std::numeric_limits<Int>::max());
  }
  if (ec != std::errc() || end != t.data() + t.size()) {
    return "expected an integer, got " + show(v.text);
  }
  out = value;
  return "";
}

std::string parse(const Scalar& v, int& out) {
  return parse_integer(v, out);
}
std::string parse(const Scalar& v, std::uint64_t& out) {
  return parse_integer(v, out);
}

std::string parse(const Scalar& v, bool& out) {
  static const std::set<std::string> yes = {"true", "True", "TRUE", "yes", "Yes",
                                            "YES",  "on",   "On",   "ON"};
  static const std::set<std::string> no = {"false", "False", "FALSE", "no", "No",
                                           "NO",    "off",   "Off",   "OFF"};
  if (!v.plain) return "expected true or false, got the string " + show(v.text);
  if (v.text.empty()) return "missing value";
  if (yes.count(v.text)) {
    out = true;
  } else if (no.count(v.text)) {
    out = false;
  } else {
    return "expected true or false, got " + show(v.text);
  }
  return "";
}

std::string parse(const Scalar& v, std::string& out) {
  out = v.text;
  return "";
}

// An enum key: one of a fixed list of names.
template <typename E>
std::string parse_enum(const Scalar& v, E& out,
                       std::initializer_list<std::pair<const char*, E>> names) {
  std::string allowed;
  for (const auto& [name, value] : names) {
    if (v.text == name) {
      out = value;
      return "";
    }
    allowed += allowed.empty() ? name : std::string(" or ") + name;
  }
  return "expected " + allowed + ", got " + show(v.text);
}

std::string parse(const Scalar& v, RestitutionModel& out) {
  return parse_enum(v, out,
                    {{"velocity_dependent", RestitutionModel::VelocityDependent},
                     {"constant", RestitutionModel::Constant}});
}

std::string parse(const Scalar& v, CollapseModel& out) {
  return parse_enum(v, out, {{"vcrit", CollapseModel::VCrit}, {"tc", CollapseModel::TC}});
}

/// Sets the field from text; returns the problem, or "" when it was set.
std::string set_field(Scene& scene, const Field& field, const Scalar& value) {
  return std::visit(
      [&](auto ref) -> std::string {
        std::remove_reference_t<decltype(ref(scene))> parsed{};
        std::string problem = parse(value, parsed);
        if (problem.empty()) ref(scene) = parsed;
        return problem;
      },
      field.ref);
}

/// What the field's value must look like ("a number"), for a wrong-type message.
std::string expected(const Field& field) {
  struct {
    std::string operator()(Ref<double>) const { return "a number"; }
    std::string operator()(Ref<int>) const { return "an integer"; }
    std::string operator()(Ref<std::uint64_t>) const { return "an integer"; }
    std::string operator()(Ref<bool>) const { return "true or false"; }
    std::string operator()(Ref<std::string>) const { return "a string"; }
    std::string operator()(Ref<RestitutionModel>) const { return "a name"; }
    std::string operator()(Ref<CollapseModel>) const { return "a name"; }
  } visitor;
  return std::visit(visitor, field.ref);
}

// ---------------------------------------------------------------------------------------
// Values to text

std::string format_double(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  return fmt::format("{}", x);
}

std::string double_quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string field_text(const Scene& scene, const Field& field) {
  Scene copy = scene;  // the references take a mutable Scene
  struct {
    Scene& s;
    std::string operator()(Ref<double> r) const { return format_double(r(s)); }
    std::string operator()(Ref<int> r) const { return fmt::format("{}", r(s)); }
    std::string operator()(Ref<std::uint64_t> r) const { return fmt::format("{}", r(s)); }
    std::string operator()(Ref<bool> r) const { return r(s) ? "true" : "false"; }
    std::string operator()(Ref<std::string> r) const { return double_quoted(r(s)); }
    std::string operator()(Ref<RestitutionModel> r) const {
      switch (r(s)) {
        case RestitutionModel::VelocityDependent:
          return "velocity_dependent";
        case RestitutionModel::Constant:
          return "constant";
      }
      return fmt::format("{}", static_cast<int>(r(s)));  // invalid: fails to load back
    }
    std::string operator()(Ref<CollapseModel> r) const {
      switch (r(s)) {
        case CollapseModel::VCrit:
          return "vcrit";
        case CollapseModel::TC:
          return "tc";
      }
      return fmt::format("{}", static_cast<int>(r(s)));
    }
  } visitor{copy};
  return std::visit(visitor, field.ref);
}

// ---------------------------------------------------------------------------------------
// Intruder contact maps

bool is_intruder_contact(const std::string& key) {
  return starts_with(key, "contact.intruder_granule") || starts_with(key, "contact.intruder_wall");
}

void mirror_granule_contacts(Scene& scene) {
  scene.intruder_granule = scene.granule_granule;
  scene.intruder_wall = scene.granule_wall;
}

// ---------------------------------------------------------------------------------------
// The YAML loader

class Loader {
 public:
  explicit Loader(std::string origin) : origin_(one_line(origin)) {}

  Scene load(const std::string& yaml) {
    if (yaml.size() > kMaxSceneBytes) {
      fail(YAML::Mark::null_mark(), "",
           fmt::format("{} bytes is too large for a scene file (at most {})", yaml.size(),
                       kMaxSceneBytes),
           "");
    }
    YAML::Node root;
    try {
      check_documents(yaml);
      root = YAML::Load(yaml);
    } catch (const YAML::Exception& e) {
      throw SceneError(location(e.mark, true) + ": invalid YAML: " + one_line(e.msg));
    }
    try {
      if (!root.IsNull()) {
        if (!root.IsMap()) {
          fail(root.Mark(), "", "the top level must be a map of sections, got " + kind(root),
               join(children("")));
        }
        walk(root, "");
      }
    } catch (const YAML::Exception& e) {  // not expected after parsing; never let it escape
      throw SceneError(location(e.mark, true) + ": YAML error: " + one_line(e.msg));
    }
    resolve_intruder_contacts();
    try {
      validate(scene_);
    } catch (const SceneError& e) {
      const auto line = lines_.find(e.key());
      const std::string where = origin_ + (line != lines_.end() ? ":" + line->second : "");
      throw SceneError(e.key(), where + ": " + one_line(e.what()));
    }
    return scene_;
  }

 private:
  /// Counts the documents. yaml-cpp 0.7's LoadAll loops forever on a stray ',' outside a
  /// flow collection (the parser restarts a document at the same position without moving
  /// on), and Load silently returns null for it; so walk the documents with a bound.
  void check_documents(const std::string& yaml) const {
    struct Starts : YAML::EventHandler {
      std::vector<YAML::Mark> marks;
      void OnDocumentStart(const YAML::Mark& mark) override { marks.push_back(mark); }
      void OnDocumentEnd() override {}
      void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
      void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
      void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                    const std::string&) override {}
      void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                           YAML::EmitterStyle::value) override {}
      void OnSequenceEnd() override {}
      void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                      YAML::EmitterStyle::value) override {}
      void OnMapEnd() override {}
    } starts;
    std::istringstream in(yaml);
    YAML::Parser parser(in);
    while (starts.marks.size() < 3 && parser.HandleNextDocument(starts)) {
      const std::size_t n = starts.marks.size();
      if (n >= 2 && starts.marks[n - 1].pos == starts.marks[n - 2].pos) {
        const YAML::Mark& mark = starts.marks[n - 1];
        const auto pos = static_cast<std::size_t>(std::max(mark.pos, 0));
        const std::string what = pos < yaml.size()
                                     ? "unexpected " + show(one_line(yaml.substr(pos, 1)))
                                     : "unexpected token";
        throw SceneError(location(mark, true) + ": invalid YAML: " + what +
                         " (a ',' outside [] or {}?)");
      }
    }
    if (starts.marks.size() > 1) {
      fail(starts.marks[1], "",
           "more than one YAML document; a scene file holds one (remove the '---')", "");
    }
  }

  std::string location(const YAML::Mark& mark, bool with_column = false) const {
    if (mark.is_null() || mark.line < 0) return origin_;
    if (with_column && mark.column >= 0) {
      return fmt::format("{}:{}:{}", origin_, mark.line + 1, mark.column + 1);
    }
    return fmt::format("{}:{}", origin_, mark.line + 1);
  }

  [[noreturn]] void fail(const YAML::Mark& mark, const std::string& key, const std::string& problem,
                         const std::string& allowed) const {
    std::string message = location(mark) + ": ";
    if (!key.empty()) message += one_line(key) + ": ";
    message += one_line(problem);
    if (!allowed.empty()) message += " (allowed: " + allowed + ")";
    throw SceneError(key, message);
  }

  /// `plain` of a scalar node from its tag; throws for tags the schema has no use for.
  bool plain(const YAML::Node& node, const YAML::Mark& mark, const std::string& key) const {
    const std::string& tag = node.Tag();
    if (tag == "?" || tag.empty()) return true;
    if (tag == "!" || tag == "tag:yaml.org,2002:str") return false;
    if (tag == "tag:yaml.org,2002:float" || tag == "tag:yaml.org,2002:int" ||
        tag == "tag:yaml.org,2002:bool") {
      return true;
    }
    fail(mark, key, "unsupported YAML tag " + show(tag),
         "no tag, or !!str, !!int, !!float, !!bool");
  }

  void walk(const YAML::Node& map, const std::string& section) {
    std::set<std::string> seen;
    for (const auto& pair : map) {
      const YAML::Node key_node = pair.first;  // copies: nodes are handles
      const YAML::Node value = pair.second;
      const YAML::Mark mark = key_node.Mark();
      if (!key_node.IsScalar()) {
        fail(mark, section, "keys must be names, got " + kind(key_node) + " as a key",
             join(children(section)));
      }
      const std::string& name = key_node.Scalar();
      const std::string key = section.empty() ? name : section + "." + name;
      if (!seen.insert(name).second) fail(mark, key, "duplicate key", "");

      if (is_section(key)) {
        sections_seen_.insert(key);
        if (value.IsNull()) continue;  // an empty section: all defaults
        if (!value.IsMap()) {
          fail(mark, key, "expected a map of keys, got " + kind(value), join(children(key)));
        }
        walk(value, key);
      } else if (const Field* field = find_field(key)) {
        if (value.IsNull()) fail(mark, key, "missing value", field->allowed);
        if (!value.IsScalar()) {
          fail(mark, key, "expected " + expected(*field) + ", got " + kind(value), field->allowed);
        }
        const std::string problem =
            set_field(scene_, *field, Scalar{value.Scalar(), plain(value, mark, key)});
        if (!problem.empty()) fail(mark, key, problem, field->allowed);
        given_.insert(key);
        if (mark.line >= 0) lines_[key] = std::to_string(mark.line + 1);
      } else {
        unknown_key(mark, section, key);
      }
    }
  }

  [[noreturn]] void unknown_key(const YAML::Mark& mark, const std::string& section,
                                const std::string& key) const {
    std::string problem = "unknown key";
    const std::string guess = suggestion(key);
    if (!guess.empty()) problem += ", did you mean " + guess + "?";
    const std::string where = section.empty() ? "at the top level" : "in " + section;
    fail(mark, key, problem + " (allowed " + where + ": " + join(children(section)) + ")", "");
  }

  /// No intruder_* map: the intruder uses the granule values. One or both present:
  /// intruder_contacts_set, and every key not given copies the granule value.
  void resolve_intruder_contacts() {
    const bool granule = sections_seen_.count("contact.intruder_granule") > 0;
    const bool wall = sections_seen_.count("contact.intruder_wall") > 0;
    scene_.intruder_contacts_set = granule || wall;
    if (!scene_.intruder_contacts_set) {
      mirror_granule_contacts(scene_);
      return;
    }
    const auto fill = [this](const std::string& map, ContactParams& target,
                             const ContactParams& source) {
      if (!given_.count(map + ".mu")) target.mu = source.mu;
      if (!given_.count(map + ".beta0")) target.beta0 = source.beta0;
      if (!given_.count(map + ".e0")) target.e0 = source.e0;
    };
    fill("contact.intruder_granule", scene_.intruder_granule, scene_.granule_granule);
    fill("contact.intruder_wall", scene_.intruder_wall, scene_.granule_wall);
  }

  std::string origin_;
  Scene scene_;
  std::set<std::string> given_;               ///< keys set by the file
  std::map<std::string, std::string> lines_;  ///< keys set by the file -> line ("12")
  std::set<std::string> sections_seen_;
};

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

}  // namespace

Scene load_scene_string(const std::string& yaml, const std::string& origin) {
  return Loader(origin).load(yaml);
}

Scene load_scene_file(const std::string& path) {
  const std::string where = one_line(path);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw SceneError(where + ": cannot read scene file: is a directory");
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw SceneError(
        where + ": cannot read scene file: " + (err != 0 ? std::strerror(err) : "cannot open"));
  }
  std::string text;
  char buffer[65536];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxSceneBytes) {
      throw SceneError(fmt::format("{}: more than {} bytes is too large for a scene file", where,
                                   kMaxSceneBytes));
    }
  }
  if (in.bad()) throw SceneError(where + ": cannot read scene file: read error");
  return load_scene_string(text, path);
}

std::string scene_to_yaml(const Scene& scene) {
  std::string out = "# vibrobed scene; keys, units and ranges: config/main_experiment.yaml\n";
  std::vector<std::string> open;  // the sections of the previous key
  for (const Field& field : fields()) {
    if (is_intruder_contact(field.key) && !scene.intruder_contacts_set) continue;
    std::vector<std::string> parts;
    for (std::size_t start = 0;;) {
      const std::size_t dot = field.key.find('.', start);
      parts.push_back(field.key.substr(start, dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) {
      ++common;
    }
    open.resize(common);
    for (std::size_t level = common; level + 1 < parts.size(); ++level) {
      if (level == 0) out += "\n";
      out += std::string(2 * level, ' ') + parts[level] + ":\n";
      open.push_back(parts[level]);
    }
    out += fmt::format("{}{}: {}  # {}\n", std::string(2 * (parts.size() - 1), ' '), parts.back(),
                       field_text(scene, field), field.doc);
    if (field.key == "contact.granule_wall.e0" && !scene.intruder_contacts_set) {
      out +=
          "  # intruder_granule, intruder_wall: not set, the intruder uses the granule "
          "values\n";
    }
  }
  return out;
}

void apply_override(Scene& scene, const std::string& dotted_key, const std::string& value) {
  const std::string key = trim(dotted_key);
  const std::string origin = "--set " + one_line(key);
  if (is_section(key)) {
    throw SceneError(key, origin + ": is a section, not a value (allowed in " + key + ": " +
                              join(children(key)) + ")");
  }
  const Field* field = find_field(key);
  if (field == nullptr) {
    std::string problem = "unknown key";
    const std::string guess = suggestion(key);
    if (!guess.empty()) problem += ", did you mean " + guess + "?";
    const std::string section = is_section(parent(key)) ? parent(key) : "";
    const std::string where = section.empty() ? "at the top level" : "in " + section;
    throw SceneError(
        key, origin + ": " + problem + " (allowed " + where + ": " + join(children(section)) + ")");
  }
  Scene updated = scene;
  if (is_intruder_contact(key) && !updated.intruder_contacts_set) {
    mirror_granule_contacts(updated);
    updated.intruder_contacts_set = true;
  }
  const std::string problem = set_field(updated, *field, Scalar{trim(value), true});
  if (!problem.empty()) {
    throw SceneError(key, origin + ": " + one_line(problem) + " (allowed: " + field->allowed + ")");
  }
  if (starts_with(key, "contact.granule_") && !updated.intruder_contacts_set) {
    mirror_granule_contacts(updated);
  }
  scene = updated;
}

void apply_overrides(Scene& scene, const std::vector<std::string>& assignments) {
  Scene updated = scene;
  for (const std::string& assignment : assignments) {
    const std::size_t eq = assignment.find('=');
    if (eq == std::string::npos) {
      throw SceneError("", "--set " + one_line(assignment) + ": expected KEY=VALUE");
    }
    apply_override(updated, assignment.substr(0, eq), assignment.substr(eq + 1));
  }
  validate(updated);
  scene = updated;
}

std::vector<std::string> scene_keys() {
  std::vector<std::string> keys;
  for (const Field& f : fields()) keys.push_back(f.key);
  return keys;
}

}  // namespace vibrobed
