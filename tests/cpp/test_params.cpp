// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "emonav/enkf.hpp"
#include "emonav/gvo.hpp"
#include "emonav/navigator.hpp"
#include "emonav/params.hpp"
#include "emonav/prediction.hpp"
#include "test_util.hpp"

namespace emonav {
namespace {

template <class P>
void expect_distinct_documented_names() {
  std::set<std::string> names;
  for (const ParamField<P>& f : param_table<P>()) {
    EXPECT_TRUE(names.insert(f.name).second) << f.name << " twice";
    EXPECT_GT(std::string(f.doc).size(), 5u) << f.name << " has no doc";
  }
  EXPECT_FALSE(names.empty());
}

TEST(Params, EveryTableNamesEachFieldOnceWithItsDoc) {
  expect_distinct_documented_names<EnkfParams>();
  expect_distinct_documented_names<PredictionParams>();
  expect_distinct_documented_names<GvoParams>();
  expect_distinct_documented_names<NavigatorParams>();
  EXPECT_EQ(param_table<GvoParams>().front().name, std::string("horizon"));
}

TEST(Params, SetParamParsesEachFieldByItsType) {
  GvoParams p;
  set_param(p, "horizon", "4.5");
  set_param(p, "resolution", "12");
  set_param(p, "resume", "false");
  EXPECT_EQ(p.horizon, 4.5);
  EXPECT_EQ(p.resolution, 12);
  EXPECT_FALSE(p.resume);
  EnkfParams e;
  set_param(e, "seed", "42");
  EXPECT_EQ(e.seed, 42u);
}

TEST(Params, SetParamNamesTheFieldAndTheBadValue) {
  GvoParams p;
  const std::string unknown = testing::error_of([&] { set_param(p, "horizn", "1", "--gvo"); });
  EXPECT_NE(unknown.find("--gvo: unknown field 'horizn'; known fields are horizon, dt"),
            std::string::npos)
      << unknown;
  EXPECT_NE(testing::error_of([&] {
              set_param(p, "horizon", "3 m", "--gvo");
            }).find("--gvo horizon must be a number, got '3 m'"),
            std::string::npos);
  EXPECT_NE(testing::error_of([&] {
              set_param(p, "resolution", "2.5");
            }).find("resolution must be an integer, got '2.5'"),
            std::string::npos);
  EXPECT_NE(testing::error_of([&] {
              set_param(p, "resume", "yes");
            }).find("resume must be true or false, got 'yes'"),
            std::string::npos);
  EnkfParams e;
  EXPECT_NE(testing::error_of([&] {
              set_param(e, "seed", "-1");
            }).find("seed must be an integer, got '-1'"),
            std::string::npos);               // not read as the largest seed
  EXPECT_EQ(p.horizon, GvoParams{}.horizon);  // a failed set changes nothing
}

}  // namespace
}  // namespace emonav
