#include <gtest/gtest.h>

#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {
std::string error_of(const std::string& text) {
  try {
    make_task(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Registry, VariantsAreAliasesOfTaskStrings) {
  EXPECT_EQ(make_task("tiger_s08")->spec().id, make_task("tiger(accuracy=0.8,horizon=20)")->spec().id);
  EXPECT_EQ(make_task("tiger_d07")->spec().id, make_task("tiger(horizon=40, stay_prob=0.9, accuracy=0.7)")->spec().id);
  EXPECT_EQ(make_task("tiger_s07")->spec().horizon, 30);
  const auto from_json =
      make_task(nlohmann::json{{"name", "tiger"}, {"accuracy", 0.8}, {"horizon", 30}, {"stay_prob", 0.9}});
  EXPECT_EQ(from_json->spec().id, make_task("tiger_d08")->spec().id);
  ASSERT_NE(find_variant(*from_json), nullptr);
  EXPECT_EQ(find_variant(*from_json)->id, "tiger_d08");
  EXPECT_EQ(find_variant(*make_task("tiger(accuracy=0.9)")), nullptr);
  // A variant object with an override is a new task.
  EXPECT_EQ(make_task(nlohmann::json{{"name", "tiger_d07"}, {"accuracy", 0.8}})->spec().id,
            make_task("tiger(accuracy=0.8,horizon=40,stay_prob=0.9)")->spec().id);
}

TEST(Registry, ErrorsListWhatExists) {
  std::string e = error_of("tigre");
  EXPECT_NE(e.find("unknown task 'tigre'"), std::string::npos) << e;
  EXPECT_NE(e.find("tiger_s08"), std::string::npos) << e;
  e = error_of("tiger(acuracy=0.7)");
  EXPECT_NE(e.find("unknown parameter 'acuracy'"), std::string::npos) << e;
  EXPECT_NE(e.find("accuracy"), std::string::npos) << e;
}

TEST(Registry, OutOfRangeParametersNameTheRange) {
  std::string e = error_of("tiger(accuracy=0.5)");
  EXPECT_NE(e.find("'accuracy'"), std::string::npos) << e;
  EXPECT_NE(e.find("(0.5, 1]"), std::string::npos) << e;
  e = error_of("tiger(stay_prob=1.5)");
  EXPECT_NE(e.find("'stay_prob'"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 1]"), std::string::npos) << e;
  e = error_of("tiger(horizon=0)");
  EXPECT_NE(e.find("'horizon'"), std::string::npos) << e;
  e = error_of("tiger(horizon=2.5)");
  EXPECT_NE(e.find("integer"), std::string::npos) << e;
  e = error_of("tiger(accuracy=high)");
  EXPECT_NE(e.find("'accuracy'"), std::string::npos) << e;
  EXPECT_NE(error_of("tiger(accuracy)").find("key=value"), std::string::npos);
}

TEST(Registry, RepeatedParametersAreRefused) {
  for (const char* text : {"tiger(accuracy=0.8,accuracy=0.7)", "tiger(name=bandit)"}) {
    try {
      make_task(text);
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("parameter '"), std::string::npos) << e.what();
    }
  }
}

TEST(Registry, ParseTaskStringWithLists) {
  const auto j = parse_task_string("oracle(targets=[1,2,3],horizon=6)");
  EXPECT_EQ(j["name"], "oracle");
  EXPECT_EQ(j["targets"], nlohmann::json::parse("[1,2,3]"));
  EXPECT_EQ(j["horizon"], 6);
}

}  // namespace metarl
