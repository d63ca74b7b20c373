#include "core/io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/hash.h"
#include "core/rng.h"

namespace mcv {
namespace {

TEST(MatrixFromJson, ReadsRowLists) {
  const Eigen::MatrixXd m = matrix_from_json(Json::parse("[[1, 2], [3, 4.5]]"), "A");
  ASSERT_EQ(m.rows(), 2);
  ASSERT_EQ(m.cols(), 2);
  EXPECT_EQ(m(1, 1), 4.5);
}

void expect_input_error(const Json& j, const std::string& fragment) {
  try {
    matrix_from_json(j, "case.json: field \"A\"");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("field \"A\""), std::string::npos) << e.what();
  }
}

TEST(MatrixFromJson, RejectsBadShapesWithTheFieldNamed) {
  expect_input_error(Json::parse("3"), "expected a matrix as a list of rows");
  expect_input_error(Json::parse("[1, 2]"), "row 0 is number");
  expect_input_error(Json::parse("[[1, 2], [3]]"), "row 1 has 1 entries, row 0 has 2");
  expect_input_error(Json::parse("[[1, \"x\"]]"), "entry [0][1] is string");
  expect_input_error(Json::parse("[]"), "non-empty");
}

TEST(Json, NonFiniteBecomesNull) {
  Eigen::MatrixXd m(1, 2);
  m << 1.0, std::nan("");
  EXPECT_EQ(matrix_to_json(m).dump(), "[[1.0,null]]");
}

TEST(WriteFileAtomic, WritesAndLeavesNoTemporary) {
  const auto dir = std::filesystem::temp_directory_path() / "mcv_io_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "out.json").string();
  write_file_atomic(path, "{}\n");
  EXPECT_EQ(read_text_file(path), "{}\n");
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file();
  EXPECT_EQ(n, 1u);
  std::filesystem::remove_all(dir);
}

TEST(ReadJsonFile, NamesFileLineAndColumn) {
  const auto path = (std::filesystem::temp_directory_path() / "mcv_bad.json").string();
  write_file_atomic(path, "{\n  \"a\": [1, 2,\n}\n");
  try {
    read_json_file(path);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
  }
  std::remove(path.c_str());
}

// A number beyond a double (nlohmann throws out_of_range 406 without a position) is bad input naming the field.
TEST(ParseJson, NumberOverflowNamesFieldLineAndColumn) {
  auto message = [](const std::string& text) {
    try {
      parse_json(text, "case.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("{\"kind\": \"care\",\n \"A\": [[0, 1], [1e400, 0]]}"),
            "case.json: line 2, column 17: field \"A[1][0]\": number 1e400 is out of the range of a double "
            "(magnitude at most 1.8e308)");
  EXPECT_EQ(message("[1, -2e999]"),
            "case.json: line 1, column 5: field \"[1]\": number -2e999 is out of the range of a double "
            "(magnitude at most 1.8e308)");
  EXPECT_NE(message("{\"a\": {\"b\": [0, {\"c\": 1e309}]}}").find("field \"a.b[1].c\""), std::string::npos);
  EXPECT_EQ(parse_json("[1e-400]", "x")[0].get<double>(), 0.0);  // underflow rounds to 0: a finite number
}

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Rng, StreamsAreReproducibleAndDistinct) {
  EXPECT_EQ(sample_stream(1, 5)(), sample_stream(1, 5)());
  EXPECT_NE(sample_stream(1, 5)(), sample_stream(1, 6)());
  EXPECT_NE(sample_stream(1, 5)(), sample_stream(2, 5)());
}

}  // namespace
}  // namespace mcv
