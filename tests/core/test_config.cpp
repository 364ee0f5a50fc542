#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "core/config.h"
#include "core/error.h"

namespace metarl {
namespace {

ConfigSchema schema() {
  ConfigField lr{"train.lr", FieldType::Number, 0.1, "learning rate"};
  lr.min = 0;
  lr.min_exclusive = true;
  ConfigField updates{"train.updates", FieldType::Int, 10, "updates"};
  updates.min = 1;
  ConfigField kind{"agent.kind", FieldType::String, "rl2", "kind"};
  kind.choices = {"rl2"};
  return ConfigSchema({lr, updates, kind, {"flag", FieldType::Bool, true, "a flag"}});
}

std::string error_of(const json& user) {
  try {
    schema().resolve(user, "cfg.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Config, DefaultsAndMerge) {
  const json r = schema().resolve(json::parse(R"({"train": {"lr": 0.5}})"), "cfg.json");
  EXPECT_DOUBLE_EQ(r["train"]["lr"].get<double>(), 0.5);
  EXPECT_EQ(r["train"]["updates"].get<int>(), 10);
  EXPECT_EQ(r["agent"]["kind"].get<std::string>(), "rl2");
}

TEST(Config, UnknownKeyNamesFileAndPath) {
  const std::string e = error_of(json::parse(R"({"train": {"lrr": 0.5}})"));
  EXPECT_NE(e.find("cfg.json"), std::string::npos) << e;
  EXPECT_NE(e.find("train.lrr"), std::string::npos) << e;
  EXPECT_NE(e.find("lr"), std::string::npos) << e;
  EXPECT_NE(error_of(json::parse(R"({"bogus": 1})")).find("'bogus'"), std::string::npos);
}

TEST(Config, WrongTypeAndRange) {
  std::string e = error_of(json::parse(R"({"train": {"updates": "many"}})"));
  EXPECT_NE(e.find("train.updates"), std::string::npos) << e;
  EXPECT_NE(e.find("integer"), std::string::npos) << e;
  e = error_of(json::parse(R"({"train": {"updates": 2.5}})"));
  EXPECT_NE(e.find("train.updates"), std::string::npos) << e;
  e = error_of(json::parse(R"({"train": {"lr": 0}})"));
  EXPECT_NE(e.find("(0, inf]"), std::string::npos) << e;
  e = error_of(json::parse(R"({"agent": {"kind": "ppo"}})"));
  EXPECT_NE(e.find("\"rl2\""), std::string::npos) << e;
  e = error_of(json::parse(R"({"flag": 1})"));
  EXPECT_NE(e.find("true or false"), std::string::npos) << e;
  e = error_of(json::parse(R"({"train": 3})"));
  EXPECT_NE(e.find("must be an object"), std::string::npos) << e;
}

TEST(Config, OverrideParsesJsonThenString) {
  json user = json::object();
  schema().apply_override(user, "train.lr=0.25");
  schema().apply_override(user, "agent.kind=rl2");
  EXPECT_DOUBLE_EQ(user["train"]["lr"].get<double>(), 0.25);
  EXPECT_EQ(user["agent"]["kind"].get<std::string>(), "rl2");
  EXPECT_THROW(schema().apply_override(user, "train.nope=1"), Error);
  EXPECT_THROW(schema().apply_override(user, "novalue"), Error);
}

TEST(Config, AnOverrideIsCheckedAtOnceAndNamesItself) {
  json user = json::object();
  try {
    schema().apply_override(user, "train.lr=abc");
    FAIL() << "a string learning rate was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--set train.lr=abc: key 'train.lr'"), std::string::npos) << e.what();
  }
  try {
    schema().apply_override(user, "train.updates", json(0), "set.train.updates");
    FAIL() << "0 updates accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("set.train.updates: key 'train.updates'", 0), 0u) << e.what();
  }
}

// Brackets a few hundred kB deep once took minutes and gigabytes, then the stack: refused at
// once, brackets inside strings not counted, and a depth our files use accepted.
TEST(Config, JsonNestedPastTheLimitIsRefusedAtOnce) {
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  try {
    reject_duplicate_keys(deep, "deep.json");
    ADD_FAILURE() << "200000 levels accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("deep.json: JSON nested more than 64 levels deep (at byte 64)"),
              std::string::npos)
        << e.what();
  }
  std::string ok = "{\"a\": \"[[[[\\\"{{{{\", \"n\": ";  // brackets in a string, an escaped quote among them
  for (int i = 1; i < kMaxJsonDepth; ++i) ok += "{\"k\": ";
  ok += "1" + std::string(kMaxJsonDepth, '}');  // kMaxJsonDepth levels in all
  EXPECT_NO_THROW(reject_duplicate_keys(ok, "ok.json"));
  EXPECT_THROW(check_json_depth("[" + ok + "]", "one more"), Error);
}

TEST(Config, RepeatedKeysAreRefusedWithTheirPath) {
  EXPECT_NO_THROW(reject_duplicate_keys(R"({"a": {"b": 1, "c": [{"b": 2}, {"b": 3}]}, "b": 4})", "ok.json"));
  for (const auto& [text, path] : std::vector<std::pair<std::string, std::string>>{
           {R"({"seed": 1, "seed": 2})", "'seed'"},
           {R"({"train": {"lr": 1, "updates": 2, "lr": 3}})", "'train.lr'"},
           {R"({"runs": [{"x": 1, "x": 2}]})", "'runs[].x'"}}) {
    try {
      reject_duplicate_keys(text, "dup.json");
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("dup.json: key " + path + " appears twice"), std::string::npos) << e.what();
    }
  }
}

TEST(Config, MarkdownListsEveryKey) {
  const ConfigSchema s = schema();
  const std::string md = s.markdown();
  for (const auto& f : s.fields()) EXPECT_NE(md.find("`" + f.path + "`"), std::string::npos);
}

}  // namespace metarl

// ---- Former key names (ConfigAlias) ----

namespace metarl {
namespace {

ConfigSchema renamed_schema() {
  ConfigField coef = number_field("loss.coef", 0.5, 0, 1, "a coefficient");
  ConfigField mean = choice_field("a2c.mean", "steps", {"steps", "horizon"}, "an algorithm's own key");
  return ConfigSchema({coef, mean, number_field("train.lr", 0.1, 0, 1, "lr", true)},
                      {{"a2c.coef", "loss.coef"}, {"old.lr", "train.lr"}});
}

std::string resolve_error(const ConfigSchema& s, const json& user) {
  try {
    s.resolve(user, "cfg.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ConfigAliases, AFormerNameResolvesUnderTheCurrentOneWithADeprecationLine) {
  std::vector<std::string> notes;
  const json r = renamed_schema().resolve(json::parse(R"({"a2c": {"coef": 0.25, "mean": "horizon"},
                                                          "old": {"lr": 0.3}})"),
                                          "cfg.json", &notes);
  EXPECT_EQ(r["loss"]["coef"], 0.25);
  EXPECT_EQ(r["a2c"], json({{"mean", "horizon"}}));  // the group's own key stays
  EXPECT_EQ(r["train"]["lr"], 0.3);
  EXPECT_FALSE(r.contains("old"));  // a section no key lives in any more goes with its last former name
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("cfg.json: key 'a2c.coef' is deprecated, it is now 'loss.coef'"), std::string::npos)
      << notes[0];
  // Under the current names there is nothing to say.
  notes.clear();
  (void)renamed_schema().resolve(json::parse(R"({"loss": {"coef": 0.25}})"), "cfg.json", &notes);
  EXPECT_TRUE(notes.empty());
}

TEST(ConfigAliases, BothNamesOrABadValueUnderTheFormerNameAreErrorsNamingIt) {
  const ConfigSchema s = renamed_schema();
  std::string e = resolve_error(s, json::parse(R"({"a2c": {"coef": 0.25}, "loss": {"coef": 0.5}})"));
  EXPECT_NE(e.find("cfg.json: keys 'a2c.coef' and 'loss.coef' are one key"), std::string::npos) << e;
  e = resolve_error(s, json::parse(R"({"a2c": {"coef": 2}})"));
  EXPECT_NE(e.find("cfg.json: key 'a2c.coef' must be a number in [0, 1], got 2"), std::string::npos) << e;
  e = resolve_error(s, json::parse(R"({"a2c": {"coeff": 0.1}})"));
  EXPECT_NE(e.find("unknown key 'a2c.coeff'"), std::string::npos) << e;
}

TEST(ConfigAliases, AnOverrideUnderEitherNameReplacesTheValueUnderBoth) {
  const ConfigSchema s = renamed_schema();
  json user = json::parse(R"({"a2c": {"coef": 0.25}})");
  s.apply_override(user, "loss.coef=0.75");  // a new-style --set over an old file
  EXPECT_EQ(s.resolve(user, "cfg.json")["loss"]["coef"], 0.75);
  user = json::parse(R"({"loss": {"coef": 0.25}})");
  s.apply_override(user, "a2c.coef=0.125");  // an old sweep file's axis over a new config
  std::vector<std::string> notes;
  EXPECT_EQ(s.resolve(user, "cfg.json", &notes)["loss"]["coef"], 0.125);
  EXPECT_EQ(notes.size(), 1u);
  EXPECT_THROW(s.apply_override(user, "a2c.coef=3"), Error);  // checked against the key's range
  EXPECT_NE(s.find_by_any_name("a2c.coef"), nullptr);
  EXPECT_EQ(s.find("a2c.coef"), nullptr);
}

TEST(ConfigAliases, FormerNamesRoundTripAndAreListedInTheTable) {
  const ConfigSchema s = renamed_schema();
  const json current = s.resolve(json::object(), "defaults");
  const json former = s.with_former_names(current);
  EXPECT_EQ(former["a2c"]["coef"], 0.5);
  EXPECT_EQ(former["old"]["lr"], 0.1);
  EXPECT_FALSE(former.contains("loss"));
  EXPECT_EQ(s.with_current_names(former, "former"), current);
  EXPECT_NE(s.markdown().find("| `a2c.coef` | `loss.coef` |"), std::string::npos);
  // A schema whose former name is a key, or names no key, is a programming error.
  EXPECT_THROW(ConfigSchema({number_field("a.b", 0, 0, 1, "")}, {{"a.b", "a.b"}}), Error);
  EXPECT_THROW(ConfigSchema({number_field("a.b", 0, 0, 1, "")}, {{"x.y", "a.z"}}), Error);
}

}  // namespace metarl
