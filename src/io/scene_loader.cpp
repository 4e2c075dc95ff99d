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
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <variant>

#include "vibrobed/core/limits.hpp"

namespace vibrobed {
namespace {

/// Scene files are small; anything bigger is not a scene (and could exhaust the parser).
constexpr std::size_t kMaxSceneBytes = std::size_t{1} << 20;

/// What the friction keys allow: the engine's carried range (vibrobed/core/limits.hpp).
const std::string kMuAllowed = "a finite number " + limits::kMu.text();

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
      {"vibration.frequency_hz", VIBROBED_FIELD(double, frequency_hz),
       "a finite number in [1, 500]", "f [Hz]"},
      {"vibration.gamma", VIBROBED_FIELD(double, gamma), "a finite number in [0, 20]",
       "Gamma = A (2 pi f)^2 / g [-]"},
      {"vibration.gravity_mps2", VIBROBED_FIELD(double, gravity_mps2),
       "a finite number in [0, 100]", "g [m/s^2]"},
      {"vibration.horizontal_amplitude_m", VIBROBED_FIELD(double, horizontal_amplitude_m),
       "a finite number in [0, 1]", "A_x of x_c = A_x sin(2 pi f_x t + phi_x), 0: off [m]"},
      {"vibration.horizontal_frequency_hz", VIBROBED_FIELD(double, horizontal_frequency_hz),
       "a finite number in [1, 500] when horizontal_amplitude_m > 0", "f_x [Hz]"},
      {"vibration.horizontal_phase_rad", VIBROBED_FIELD(double, horizontal_phase_rad),
       "a finite number", "phi_x [rad]"},
      {"granule.count", VIBROBED_FIELD(int, num_granules), "an integer in [1, 100000]",
       "N, number of granules [-]"},
      {"granule.diameter_m", VIBROBED_FIELD(double, granule_diameter_m),
       "a finite number in [1e-06, 1]", "d0 [m]"},
      {"granule.mass_kg", VIBROBED_FIELD(double, granule_mass_kg),
       "a finite number in [1e-12, 1000]", "m0 [kg]"},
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
    f.push_back({"contact." + map + ".mu", mu, kMuAllowed, "Coulomb friction [-]"});
    f.push_back({"contact." + map + ".beta0", beta0, "a finite number in [-1, 1]",
                 "maximum tangential restitution [-]"});
    f.push_back({"contact." + map + ".e0", e0, "a finite number in [0, 1]",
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
      {"collapse.tc_smooth", VIBROBED_FIELD(bool, tc_smooth), "true or false",
       "TC collisions of a disk in a burst are also frictionless"},
      {"collapse.v_rebound_mps", VIBROBED_FIELD(double, v_rebound_mps), "a finite number in [0, 1]",
       "minimum normal rebound speed, 0: off [m/s]"},
      {"collapse.jam_clusters", VIBROBED_FIELD(bool, jam_clusters), "true or false",
       "resolve a collapse rule's jammed contacts as one plastic cluster"},
      {"collapse.rest_speed_mps", VIBROBED_FIELD(double, rest_speed_mps),
       "a finite number in [0, 1]",
       "rest state: freeze a bed slower than this on a floor at <= 1 g, 0: off [m/s]"},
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

// ---------------------------------------------------------------------------------------
// List entries: `intruders:` (and the one-entry shorthand `intruder:`) and
// `vibration.protocol:`. Each entry is a map whose keys (dotted when nested) come from a
// small table of its own, like fields() for the scene.

template <typename T>
struct ItemField {
  std::string key;  ///< dotted key inside the entry ("contact.granule.mu")
  std::string allowed;
  std::string doc;
  /// Sets the value from text; returns the problem or "".
  std::string (*set)(T&, const std::string& text, bool plain);
  /// The value as YAML text, "" when unset (not written).
  std::string (*text)(const T&);
};

std::string parse_number_text(const std::string& text, bool plain, double& out);
std::string format_number(double x);
std::string one_line(const std::string& s);

#define VIBROBED_ITEM_NUMBER(T, member)                          \
  [](T& t, const std::string& text, bool plain) -> std::string { \
    double v = 0;                                                \
    std::string p = parse_number_text(text, plain, v);           \
    if (p.empty()) t.member = v;                                 \
    return p;                                                    \
  },                                                             \
      [](const T& t) -> std::string { return format_number(t.member); }
#define VIBROBED_ITEM_OPTIONAL(T, member)                        \
  [](T& t, const std::string& text, bool plain) -> std::string { \
    double v = 0;                                                \
    std::string p = parse_number_text(text, plain, v);           \
    if (p.empty()) t.member = v;                                 \
    return p;                                                    \
  },                                                             \
      [](const T& t) -> std::string { return t.member ? format_number(*t.member) : ""; }
#define VIBROBED_ITEM_CONTACT(T, member, part)                                  \
  [](T& t, const std::string& text, bool plain) -> std::string {                \
    double v = 0;                                                               \
    std::string p = parse_number_text(text, plain, v);                          \
    if (p.empty()) {                                                            \
      if (!t.member) t.member = ContactParams{kNaNValue, kNaNValue, kNaNValue}; \
      t.member->part = v;                                                       \
    }                                                                           \
    return p;                                                                   \
  },                                                                            \
      [](const T& t) -> std::string { return t.member ? format_number(t.member->part) : ""; }

constexpr double kNaNValue = std::numeric_limits<double>::quiet_NaN();

std::string replace_rule_text(ReplaceRule r) {
  switch (r) {
    case ReplaceRule::Highest:
      return "highest";
    case ReplaceRule::Nearest:
      return "nearest";
    case ReplaceRule::Random:
      return "random";
  }
  return fmt::format("{}", static_cast<int>(r));
}

const std::vector<ItemField<IntruderSpec>>& intruder_fields() {
  static const std::vector<ItemField<IntruderSpec>> table = {
      {"insert_time_s", "a finite number >= 0", "t0, insertion time [s]",
       VIBROBED_ITEM_NUMBER(IntruderSpec, insert_time_s)},
      {"diameter_ratio", "a finite number in [0.1, 100000] that fits the box", "d_I / d0 [-]",
       VIBROBED_ITEM_NUMBER(IntruderSpec, diameter_ratio)},
      {"mass_ratio", "a finite number in [0.001, 10000]", "m_I / m0 [-]",
       VIBROBED_ITEM_NUMBER(IntruderSpec, mass_ratio)},
      {"height_d0", "a finite number > 0, between floor and ceiling",
       "centre height above the mean floor / d0 [-]",
       VIBROBED_ITEM_NUMBER(IntruderSpec, height_d0)},
      {"x_d0", "a finite number in the box (periodic: [0, W/d0); walls: clear of them)",
       "centre x / d0, container frame, default W/2 [-]",
       VIBROBED_ITEM_OPTIONAL(IntruderSpec, x_d0)},
      {"replaces", "highest, nearest or random", "which granule it replaces, default highest",
       [](IntruderSpec& t, const std::string& text, bool) -> std::string {
         for (ReplaceRule r : {ReplaceRule::Highest, ReplaceRule::Nearest, ReplaceRule::Random}) {
           if (text == replace_rule_text(r)) {
             t.replaces = r;
             return "";
           }
         }
         return "expected highest, nearest or random, got \"" + one_line(text) + "\"";
       },
       [](const IntruderSpec& t) -> std::string { return replace_rule_text(t.replaces); }},
      {"inertia_factor", "a finite number in (0, 1]",
       "q in its I = q m a^2, default granule.inertia_factor [-]",
       VIBROBED_ITEM_OPTIONAL(IntruderSpec, inertia_factor)},
      {"contact.granule.mu", kMuAllowed, "own intruder-granule friction [-]",
       VIBROBED_ITEM_CONTACT(IntruderSpec, granule_contact, mu)},
      {"contact.granule.beta0", "a finite number in [-1, 1]", "own tangential restitution cap [-]",
       VIBROBED_ITEM_CONTACT(IntruderSpec, granule_contact, beta0)},
      {"contact.granule.e0", "a finite number in [0, 1]", "own restitution slope [-]",
       VIBROBED_ITEM_CONTACT(IntruderSpec, granule_contact, e0)},
      {"contact.wall.mu", kMuAllowed, "own intruder-wall friction [-]",
       VIBROBED_ITEM_CONTACT(IntruderSpec, wall_contact, mu)},
      {"contact.wall.beta0", "a finite number in [-1, 1]", "own tangential restitution cap [-]",
       VIBROBED_ITEM_CONTACT(IntruderSpec, wall_contact, beta0)},
      {"contact.wall.e0", "a finite number in [0, 1]", "own restitution slope [-]",
       VIBROBED_ITEM_CONTACT(IntruderSpec, wall_contact, e0)},
  };
  return table;
}

const std::vector<ItemField<ProtocolStep>>& protocol_fields() {
  static const std::vector<ItemField<ProtocolStep>> table = {
      {"at_s", "a finite number in [0, 1e9], >= the previous at_s + ramp_s",
       "start, from t = 0 [s]", VIBROBED_ITEM_NUMBER(ProtocolStep, at_s)},
      {"frequency_hz", "a finite number in [1, 500]", "target f, default: keep [Hz]",
       VIBROBED_ITEM_OPTIONAL(ProtocolStep, frequency_hz)},
      {"gamma", "a finite number in [0, 20]", "target Gamma, default: keep (not with amplitude_m)",
       VIBROBED_ITEM_OPTIONAL(ProtocolStep, gamma)},
      {"amplitude_m", "a finite number >= 0, Gamma in [0, 20]", "target A, default: keep [m]",
       VIBROBED_ITEM_OPTIONAL(ProtocolStep, amplitude_m)},
      {"ramp_s", "a finite number in [0, 1e6]", "ramp length, 0: a step [s]",
       VIBROBED_ITEM_NUMBER(ProtocolStep, ramp_s)},
      {"horizontal_amplitude_m", "a finite number in [0, 1]", "target A_x, default: keep [m]",
       VIBROBED_ITEM_OPTIONAL(ProtocolStep, horizontal_amplitude_m)},
      {"horizontal_frequency_hz", "a finite number in [1, 500]", "target f_x, default: keep [Hz]",
       VIBROBED_ITEM_OPTIONAL(ProtocolStep, horizontal_frequency_hz)},
  };
  return table;
}

#undef VIBROBED_ITEM_NUMBER
#undef VIBROBED_ITEM_OPTIONAL
#undef VIBROBED_ITEM_CONTACT

template <typename T>
const ItemField<T>* find_item_field(const std::vector<ItemField<T>>& table,
                                    const std::string& key) {
  for (const auto& f : table)
    if (f.key == key) return &f;
  return nullptr;
}

template <typename T>
std::string item_keys(const std::vector<ItemField<T>>& table) {
  std::string out;
  for (const auto& f : table) out += (out.empty() ? "" : ", ") + f.key;
  return out;
}

/// One entry as a YAML flow map: {key: value, contact: {granule: {mu: ...}}}.
template <typename T>
std::string item_yaml(const std::vector<ItemField<T>>& table, const T& item) {
  std::vector<std::pair<std::string, std::string>> plain;
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> nested;
  std::vector<std::string> nested_order;
  for (const auto& f : table) {
    const std::string v = f.text(item);
    if (v.empty()) continue;
    const auto dot = f.key.find('.');
    if (dot == std::string::npos) {
      plain.emplace_back(f.key, v);
    } else {  // contact.granule.mu: group by "contact.granule"
      const auto last = f.key.rfind('.');
      const std::string group = f.key.substr(0, last);
      if (!nested.count(group)) nested_order.push_back(group);
      nested[group].emplace_back(f.key.substr(last + 1), v);
    }
  }
  std::string out = "{";
  bool first = true;
  for (const auto& [k, v] : plain) {
    out += (first ? "" : ", ") + k + ": " + v;
    first = false;
  }
  // Nested groups share their first part ("contact"): {contact: {granule: {...}, wall: {...}}}.
  std::map<std::string, std::vector<std::string>> by_head;
  std::vector<std::string> heads;
  for (const std::string& g : nested_order) {
    const std::string head = g.substr(0, g.find('.')), tail = g.substr(g.find('.') + 1);
    if (!by_head.count(head)) heads.push_back(head);
    std::string inner = tail + ": {";
    bool f2 = true;
    for (const auto& [k, v] : nested[g]) {
      inner += (f2 ? "" : ", ") + k + ": " + v;
      f2 = false;
    }
    by_head[head].push_back(inner + "}");
  }
  for (const std::string& h : heads) {
    std::string inner;
    for (const std::string& part : by_head[h]) inner += (inner.empty() ? "" : ", ") + part;
    out += (first ? "" : ", ") + h + ": {" + inner + "}";
    first = false;
  }
  return out + "}";
}

/// Every proper prefix of a key is a section: "contact", "contact.granule_granule", ...
const std::set<std::string>& sections() {
  static const std::set<std::string> table = [] {
    std::set<std::string> s = {"intruder"};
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
  if (section == "intruder") {
    out.push_back("enabled");
    for (const auto& f : intruder_fields()) {
      const std::string child = f.key.substr(0, f.key.find('.'));
      if (std::find(out.begin(), out.end(), child) == out.end()) out.push_back(child);
    }
    return out;
  }
  const std::string prefix = section.empty() ? "" : section + ".";
  for (const Field& f : fields()) {
    if (!starts_with(f.key, prefix)) continue;
    const std::string rest = f.key.substr(prefix.size());
    const std::string child = rest.substr(0, rest.find('.'));
    if (std::find(out.begin(), out.end(), child) == out.end()) out.push_back(child);
  }
  // The lists, where they sit in the file.
  if (section.empty()) {
    const auto at = std::find(out.begin(), out.end(), "run");
    out.insert(at, {"intruder", "intruders"});
    out.erase(std::unique(out.begin(), out.end()), out.end());
  } else if (section == "vibration") {
    out.push_back("protocol");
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

std::string parse_number_text(const std::string& text, bool plain, double& out) {
  return parse(Scalar{text, plain}, out);
}

std::string format_number(double x) {
  return format_double(x);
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
      resolve_intruders();
      validate(scene_);
    } catch (const SceneError& e) {
      std::string key = e.key(), what = e.what();
      // The shorthand's entry is named as the file names it: intruder.*, not intruders.0.*.
      const std::string entry = "intruders.0.";
      const auto line = lines_.find(key);
      if (shorthand_given_ && starts_with(key, entry)) {
        key = "intruder." + key.substr(entry.size());
        for (std::size_t at; (at = what.find(entry)) != std::string::npos;)
          what.replace(at, entry.size(), "intruder.");
      }
      if (starts_with(what, origin_)) throw SceneError(key, what);  // from resolve_intruders
      const std::string where = origin_ + (line != lines_.end() ? ":" + line->second : "");
      throw SceneError(key, where + ": " + one_line(what));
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

      if (key == "intruders") {
        if (value.IsNull()) continue;
        if (!value.IsSequence())
          fail(mark, key, "expected a list of intruders, got " + kind(value),
               "a list of maps with keys " + item_keys(intruder_fields()));
        intruders_given_ = true;
        for (std::size_t k = 0; k < value.size(); ++k) {
          IntruderSpec spec;
          walk_item(intruder_fields(), value[k], "intruders." + std::to_string(k), "", spec,
                    nullptr);
          scene_.intruders.push_back(spec);
        }
        continue;
      }
      if (key == "intruder") {
        if (value.IsNull()) continue;
        if (!value.IsMap())
          fail(mark, key, "expected a map of keys, got " + kind(value), join(children(key)));
        shorthand_given_ = true;
        walk_item(intruder_fields(), value, "intruder", "", shorthand_, &shorthand_enabled_);
        continue;
      }
      if (key == "vibration.protocol") {
        if (value.IsNull()) continue;
        if (!value.IsSequence())
          fail(mark, key, "expected a list of steps, got " + kind(value),
               "a list of maps with keys " + item_keys(protocol_fields()));
        for (std::size_t k = 0; k < value.size(); ++k) {
          ProtocolStep step;
          walk_item(protocol_fields(), value[k], "vibration.protocol." + std::to_string(k), "",
                    step, nullptr);
          scene_.protocol.push_back(step);
        }
        continue;
      }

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

  /// One list entry (or the `intruder:` map): keys from `table`, nested maps as dotted keys.
  /// `enabled`: the shorthand's extra key (nullptr: not allowed).
  template <typename T>
  void walk_item(const std::vector<ItemField<T>>& table, const YAML::Node& map,
                 const std::string& prefix, const std::string& path, T& item, bool* enabled) {
    const std::string where = path.empty() ? prefix : prefix + "." + path;
    if (!map.IsMap()) {
      fail(map.Mark(), where, "expected a map of keys, got " + kind(map), item_keys(table));
    }
    std::set<std::string> seen;
    for (const auto& pair : map) {
      const YAML::Node key_node = pair.first;
      const YAML::Node value = pair.second;
      const YAML::Mark mark = key_node.Mark();
      if (!key_node.IsScalar()) fail(mark, where, "keys must be names", item_keys(table));
      const std::string name = key_node.Scalar();
      const std::string dotted = path.empty() ? name : path + "." + name;
      const std::string key = prefix + "." + dotted;
      if (!seen.insert(name).second) fail(mark, key, "duplicate key", "");
      if (enabled && path.empty() && name == "enabled") {
        bool on = true;
        if (!value.IsScalar()) fail(mark, key, "expected true or false", "true or false");
        const std::string problem = parse(Scalar{value.Scalar(), plain(value, mark, key)}, on);
        if (!problem.empty()) fail(mark, key, problem, "true or false");
        *enabled = on;
        continue;
      }
      if (value.IsMap()) {
        bool group = false;
        for (const auto& f : table) group = group || starts_with(f.key, dotted + ".");
        if (!group) fail(mark, key, "unknown key", item_keys(table));
        walk_item(table, value, prefix, dotted, item, nullptr);
        continue;
      }
      const ItemField<T>* field = find_item_field(table, dotted);
      if (field == nullptr) {
        fail(mark, key, "unknown key (allowed in " + where + ": " + item_keys(table) + ")", "");
      }
      if (value.IsNull()) fail(mark, key, "missing value", field->allowed);
      if (!value.IsScalar())
        fail(mark, key, "expected a value, got " + kind(value), field->allowed);
      const std::string problem = field->set(item, value.Scalar(), plain(value, mark, key));
      if (!problem.empty()) fail(mark, key, problem, field->allowed);
      if (mark.line >= 0) {
        lines_[key] = std::to_string(mark.line + 1);
        if (prefix == "intruder") lines_["intruders.0." + dotted] = lines_[key];
      }
    }
  }

  /// The intruder list: the shorthand becomes entry 0; partly given own contact maps take the
  /// rest from the scene's intruder contacts.
  void resolve_intruders() {
    if (shorthand_given_ && intruders_given_) {
      fail(YAML::Mark::null_mark(), "intruder",
           "give intruder (one) or intruders (a list), not both", "");
    }
    if (shorthand_given_) {
      if (shorthand_enabled_) {
        scene_.intruders.assign(1, shorthand_);
      } else {
        validate_intruder_keys(shorthand_, "intruder");  // checked, though not inserted
      }
    }
    for (IntruderSpec& in : scene_.intruders) {
      auto fill = [](std::optional<ContactParams>& c, const ContactParams& from) {
        if (!c) return;
        if (std::isnan(c->mu)) c->mu = from.mu;
        if (std::isnan(c->beta0)) c->beta0 = from.beta0;
        if (std::isnan(c->e0)) c->e0 = from.e0;
      };
      fill(in.granule_contact, scene_.intruder_granule);
      fill(in.wall_contact, scene_.intruder_wall);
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
  bool intruders_given_ = false, shorthand_given_ = false, shorthand_enabled_ = true;
  IntruderSpec shorthand_;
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
    if (field.key == "vibration.horizontal_phase_rad" && !scene.protocol.empty()) {
      out += "  protocol:  # at_s, frequency_hz, gamma | amplitude_m, ramp_s, horizontal_*\n";
      for (const ProtocolStep& st : scene.protocol)
        out += "    - " + item_yaml(protocol_fields(), st) + "\n";
    }
    if (field.key == "collapse.rest_speed_mps") {
      open.clear();
      out += scene.intruders.empty() ? "\nintruders: []  # none\n"
                                     : "\nintruders:  # inserted at insert_time_s; ids 0, 1, ...\n";
      for (const IntruderSpec& in : scene.intruders)
        out += "  - " + item_yaml(intruder_fields(), in) + "\n";
    }
    if (field.key == "contact.granule_wall.e0" && !scene.intruder_contacts_set) {
      out +=
          "  # intruder_granule, intruder_wall: not set, the intruder uses the granule "
          "values\n";
    }
  }
  return out;
}

namespace {

// --set intruder.KEY (the first intruder; intruder.enabled adds or removes it) and
// --set intruders.K.KEY (K = the count appends one).
void apply_intruder_override(Scene& scene, const std::string& key, const std::string& value,
                             const std::string& origin) {
  const bool shorthand = starts_with(key, "intruder.");
  std::string rest = key.substr(shorthand ? 9 : 10);
  std::size_t k = 0;
  if (!shorthand) {
    const std::size_t dot = rest.find('.');
    const std::string index = rest.substr(0, dot);
    const auto [end, ec] = std::from_chars(index.data(), index.data() + index.size(), k);
    if (dot == std::string::npos || ec != std::errc() || end != index.data() + index.size())
      throw SceneError(key, origin + ": expected intruders.K.KEY with K = 0, 1, ... (keys: " +
                                item_keys(intruder_fields()) + ")");
    rest = rest.substr(dot + 1);
  }
  if (shorthand && rest == "enabled") {
    bool on = false;
    const std::string problem = parse(Scalar{trim(value), true}, on);
    if (!problem.empty())
      throw SceneError(key, origin + ": " + problem + " (allowed: true or false)");
    if (!on) {
      scene.intruders.clear();
    } else if (scene.intruders.empty()) {
      scene.intruders.emplace_back();
    }
    return;
  }
  const ItemField<IntruderSpec>* field = find_item_field(intruder_fields(), rest);
  if (field == nullptr)
    throw SceneError(key, origin + ": unknown key (allowed: " + item_keys(intruder_fields()) +
                              (shorthand ? ", enabled" : "") + ")");
  if (shorthand && scene.intruders.empty())
    throw SceneError(key, origin + ": the scene has no intruder: set intruder.enabled=true first");
  if (k > scene.intruders.size())
    throw SceneError(key, fmt::format("{}: the scene has {} intruders: K must be at most {}",
                                      origin, scene.intruders.size(), scene.intruders.size()));
  if (k == scene.intruders.size()) scene.intruders.emplace_back();
  IntruderSpec& in = scene.intruders[k];
  const std::string problem = field->set(in, trim(value), true);
  if (!problem.empty())
    throw SceneError(key, origin + ": " + one_line(problem) + " (allowed: " + field->allowed + ")");
  auto fill = [](std::optional<ContactParams>& c, const ContactParams& from) {
    if (!c) return;
    if (std::isnan(c->mu)) c->mu = from.mu;
    if (std::isnan(c->beta0)) c->beta0 = from.beta0;
    if (std::isnan(c->e0)) c->e0 = from.e0;
  };
  fill(in.granule_contact, scene.intruder_granule);
  fill(in.wall_contact, scene.intruder_wall);
}

}  // namespace

void apply_override(Scene& scene, const std::string& dotted_key, const std::string& value) {
  const std::string key = trim(dotted_key);
  const std::string origin = "--set " + one_line(key);
  if (starts_with(key, "intruder.") || starts_with(key, "intruders.")) {
    apply_intruder_override(scene, key, value, origin);
    return;
  }
  if (key == "vibration.protocol" || starts_with(key, "vibration.protocol.")) {
    throw SceneError(key, origin + ": vibration.protocol is a list: write it in the scene file");
  }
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

std::vector<std::string> intruder_keys() {
  std::vector<std::string> keys;
  for (const auto& f : intruder_fields()) keys.push_back(f.key);
  return keys;
}

std::vector<std::string> protocol_keys() {
  std::vector<std::string> keys;
  for (const auto& f : protocol_fields()) keys.push_back(f.key);
  return keys;
}

}  // namespace vibrobed
