#pragma once
// The TOML reader of the scene parser: typed reads of one table's keys with file:line:col in
// every message, unknown keys caught with a suggestion (../shared/STYLE.md). Internal to
// glint_scenes.
#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>
#include <string>
#include <vector>

#define TOML_EXCEPTIONS 1
#include <toml++/toml.h>

#include "glint/optics/error.h"
#include "glint/optics/vec.h"

namespace glint::scenes {

std::size_t editDistance(const std::string& a, const std::string& b);

namespace detail {

inline std::string fmtNum(double v) {
  std::ostringstream os;
  os.precision(15);
  os << v;
  return os.str();
}

inline const char* typeName(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "array";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    default: return "nothing";
  }
}

inline std::string whereOf(const toml::source_region& src, const std::string& fallbackFile) {
  const std::string path = src.path ? *src.path : fallbackFile;
  if (path.rfind("--set ", 0) == 0) return path + ": ";
  if (src.begin.line == 0) return path + ": ";
  return path + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column) + ": ";
}

// The source of a node, or of the first of its descendants that has one: a table that a
// --set created on its way to the value has none of its own, its value does.
inline const toml::source_region& sourceOf(const toml::node& n) {
  if (n.source().path) return n.source();
  if (const toml::table* t = n.as_table())
    for (auto&& [k, v] : *t)
      if (const auto& src = sourceOf(v); src.path) return src;
  if (const toml::array* a = n.as_array())
    for (const auto& v : *a)
      if (const auto& src = sourceOf(v); src.path) return src;
  return n.source();
}

// The keys the TableReaders of one parse looked up, per table (../shared/STYLE.md: report
// every key nobody read; pbrt's ParsedParameter::lookedUp). A Scope installs a ledger for the
// parse on this thread; check() then reports a key of a read table that no code looked at.
class KeyLedger {
public:
  struct Entry {
    const toml::table* table;
    std::string prefix, file;
    std::vector<std::string> read;
  };
  Entry& entry(const toml::table& t, const std::string& prefix, const std::string& file) {
    for (auto& e : m_entries)
      if (e.table == &t) return e;
    m_entries.push_back(Entry{&t, prefix, file, {}});
    return m_entries.back();
  }
  // InputError at the first key (in table order) of a read table that nothing looked up.
  void check() const {
    for (const auto& e : m_entries)
      for (auto&& [key, node] : *e.table) {
        const std::string k(key.str());
        if (std::find(e.read.begin(), e.read.end(), k) != e.read.end()) continue;
        const auto& src = key.source().path ? key.source() : sourceOf(node);
        throw InputError(whereOf(src, e.file) + (e.prefix.empty() ? k : e.prefix + "." + k) +
                         " is not used: glint reads no value from it in this scene");
      }
  }
  static KeyLedger*& current() {
    static thread_local KeyLedger* ledger = nullptr;
    return ledger;
  }
  struct Scope {
    explicit Scope(KeyLedger& l) : m_prev(current()) { current() = &l; }
    ~Scope() { current() = m_prev; }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

  private:
    KeyLedger* m_prev;
  };

private:
  std::deque<Entry> m_entries;  // stable addresses
};

// Reads one TOML table: every key it may hold is declared up front, so unknown keys are
// caught with a suggestion; every key it looks up is recorded in the parse's KeyLedger.
class TableReader {
public:
  TableReader(const toml::table& table, std::string prefix, std::string file,
              std::initializer_list<const char*> allowed)
      : TableReader(table, std::move(prefix), std::move(file), std::vector<const char*>(allowed)) {}
  TableReader(const toml::table& table, std::string prefix, std::string file, const std::vector<const char*>& allowed)
      : TableReader(table, std::move(prefix), std::move(file), std::vector<std::string>(allowed.begin(), allowed.end())) {}
  // A table whose keys are names the user chooses (materials, joints, mesh parts): pass
  // keysOf(table) as `allowed`.
  static std::vector<std::string> keysOf(const toml::table& t) {
    std::vector<std::string> k;
    for (auto&& [key, node] : t) k.emplace_back(key.str());
    return k;
  }
  TableReader(const toml::table& table, std::string prefix, std::string file, std::vector<std::string> allowed)
      : m_table(table), m_prefix(std::move(prefix)), m_file(std::move(file)), m_allowed(std::move(allowed)) {
    if (KeyLedger* l = KeyLedger::current()) m_ledger = &l->entry(m_table, m_prefix, m_file);
    for (auto&& [key, node] : m_table) {
      const std::string k(key.str());
      if (std::find(m_allowed.begin(), m_allowed.end(), k) != m_allowed.end()) continue;
      std::string best;
      std::size_t bestD = 1000;
      for (const auto& a : m_allowed) {
        const std::size_t d = editDistance(k, a);
        if (d < bestD) bestD = d, best = a;
      }
      // A key inserted by --set has no source of its own: use its value's.
      const auto& src = key.source().path ? key.source() : sourceOf(node);
      std::string msg = whereOf(src, m_file) + "unknown key " + name(k);
      if (!best.empty() && bestD <= std::max<std::size_t>(2, k.size() / 3)) {
        msg += " (did you mean " + name(best) + "?)";
      } else {
        msg += " (valid keys here:";
        for (const auto& a : m_allowed) msg += " " + a;
        msg += ")";
      }
      throw InputError(msg);
    }
  }

  std::string name(const std::string& key) const { return m_prefix.empty() ? key : m_prefix + "." + key; }
  const std::string& prefix() const { return m_prefix; }
  const std::string& file() const { return m_file; }
  const toml::table& table() const { return m_table; }
  std::string whereTable() const { return whereOf(m_table.source(), m_file); }
  std::string where(const toml::node& n) const { return whereOf(n.source(), m_file); }

  const toml::node* get(const std::string& key) const {
    if (m_ledger && std::find(m_ledger->read.begin(), m_ledger->read.end(), key) == m_ledger->read.end()) {
      m_ledger->read.push_back(key);
    }
    return m_table.get(key);
  }
  bool has(const std::string& key) const { return get(key) != nullptr; }

  [[noreturn]] void fail(const toml::node& n, const std::string& key, const std::string& what) const {
    throw InputError(where(n) + name(key) + " " + what);
  }
  [[noreturn]] void missing(const std::string& key, const std::string& why = "") const {
    throw InputError(whereTable() + name(key) + " is required" + (why.empty() ? "" : " (" + why + ")"));
  }

  const toml::node& require(const std::string& key, const std::string& why = "") const {
    const toml::node* n = get(key);
    if (!n) missing(key, why);
    return *n;
  }

  double number(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_floating_point()) {
      if (!std::isfinite(v->get())) fail(n, key, "must be finite (got " + fmtNum(v->get()) + ")");
      return v->get();
    }
    if (auto v = n.as_integer()) return static_cast<double>(v->get());
    fail(n, key, std::string("must be a number (got ") + typeName(n) + ")");
  }
  double number(const std::string& key, double def) const {
    const toml::node* n = get(key);
    return n ? number(*n, key) : def;
  }
  std::int64_t integer(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_integer()) return v->get();
    fail(n, key, std::string("must be an integer (got ") + typeName(n) + ")");
  }
  std::string string(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_string()) return v->get();
    fail(n, key, std::string("must be a string (got ") + typeName(n) + ")");
  }
  const toml::table& subtable(const toml::node& n, const std::string& key) const {
    if (auto t = n.as_table()) return *t;
    fail(n, key, std::string("must be a table (got ") + typeName(n) + ")");
  }
  Vec3 vec3(const toml::node& n, const std::string& key) const {
    const toml::array* a = n.as_array();
    if (!a) fail(n, key, std::string("must be an array of 3 numbers (got ") + typeName(n) + ")");
    if (a->size() != 3) fail(n, key, "must have 3 components (got " + std::to_string(a->size()) + ")");
    Vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = number(*a->get(static_cast<std::size_t>(i)), key + "[" + std::to_string(i) + "]");
    return v;
  }

  // Range checks: "object.radius must be > 0 (got -1)".
  void positive(const toml::node& n, const std::string& key, double v) const {
    if (!(v > 0.0)) fail(n, key, "must be > 0 (got " + fmtNum(v) + ")");
  }
  void nonNegative(const toml::node& n, const std::string& key, double v) const {
    if (!(v >= 0.0)) fail(n, key, "must be >= 0 (got " + fmtNum(v) + ")");
  }
  void inRange(const toml::node& n, const std::string& key, double v, double lo, bool loOpen, double hi,
               bool hiOpen) const {
    const bool ok = (loOpen ? v > lo : v >= lo) && (hiOpen ? v < hi : v <= hi);
    if (!ok) {
      fail(n, key, std::string("must be in ") + (loOpen ? "(" : "[") + fmtNum(lo) + ", " + fmtNum(hi) +
                       (hiOpen ? ")" : "]") + " (got " + fmtNum(v) + ")");
    }
  }

private:
  const toml::table& m_table;
  std::string m_prefix, m_file;
  std::vector<std::string> m_allowed;
  KeyLedger::Entry* m_ledger = nullptr;
};

// --set KEY=VALUE: VALUE is a TOML value; a bare word that is not valid TOML is taken as a
// string (so --set simulation.model=raytrace works without quotes). InputError naming the flag.
void applyOverride(toml::table& root, const std::string& arg);

}  // namespace detail
}  // namespace glint::scenes
