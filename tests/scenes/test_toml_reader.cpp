// The scene parser's TOML reader (scenes/src/toml_reader.h): unknown keys, and keys declared
// but never looked up, are input errors naming file:line:col and the key.
#include <gtest/gtest.h>

#include <functional>
#include <string_view>

#include "toml_reader.h"

using namespace glint;
using namespace glint::scenes::detail;

namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST(TomlReader, AKeyNobodyLookedUpIsAnInputError) {
  const toml::table root = toml::parse(std::string_view("[object]\nshape = \"sphere\"\nradius = 1.0\nspare = 2.0\n"), std::string_view("s.toml"));
  KeyLedger ledger;
  {
    const KeyLedger::Scope scope(ledger);
    const TableReader top(root, "", "s.toml", {"object"});
    const TableReader obj(top.subtable(*top.get("object"), "object"), "object", "s.toml", {"shape", "radius", "spare"});
    obj.get("shape");
    obj.has("radius");
  }
  EXPECT_EQ(errorOf([&] { ledger.check(); }), "s.toml:4:1: object.spare is not used: glint reads no value from it in this scene");
  // Looked up through a second reader of the same table: every key was read.
  KeyLedger all;
  {
    const KeyLedger::Scope scope(all);
    const TableReader top(root, "", "s.toml", {"object"});
    const toml::table& t = top.subtable(*top.get("object"), "object");
    TableReader(t, "object", "s.toml", {"shape", "radius", "spare"}).get("shape");
    const TableReader again(t, "object", "s.toml", {"shape", "radius", "spare"});
    again.get("radius");
    again.get("spare");
  }
  EXPECT_EQ(errorOf([&] { all.check(); }), "<no error>");
  EXPECT_EQ(KeyLedger::current(), nullptr);  // the scopes restored the thread's ledger
}

TEST(TomlReader, AnUnknownKeyIsNamedWithTheNearestValidOne) {
  const toml::table root = toml::parse(std::string_view("[object]\nradiuss = 1.0\n"), std::string_view("s.toml"));
  const TableReader top(root, "", "s.toml", {"object"});
  EXPECT_EQ(errorOf([&] { TableReader(top.subtable(*top.get("object"), "object"), "object", "s.toml", {"shape", "radius"}); }),
            "s.toml:2:1: unknown key object.radiuss (did you mean object.radius?)");
}
