// The IDL reader: flattened schemas stand alone, and recorded CDR decodes
// to the values that were serialized.
#include "toehold/services/idl_schema.hpp"

#include <dds/ddsi/ddsi_cdrstream.h>
#include <gtest/gtest.h>

#include <cmath>

#include "../../tests/fixtures/sample_fill.hpp"
#include "toehold/services/topics.hpp"

namespace toehold::services {
namespace {

TEST(IdlSchema, EveryTopicTypeFlattensToStandaloneIdl) {
  const IdlSchema& idl = IdlSchema::Builtin();
  for (const TopicInfo& t : kAllTopics) {
    const std::string name(t.type_name);
    ASSERT_TRUE(idl.Has(name)) << name;
    const std::string flat = idl.Flattened(name);
    // It parses on its own and still defines the type.
    const IdlSchema again = IdlSchema::Parse(flat, name);
    EXPECT_TRUE(again.Has(name)) << flat;
    EXPECT_EQ(again.Columns(name), idl.Columns(name));
  }
  const std::string flat = idl.Flattened("toehold::msg::JointCommand");
  EXPECT_NE(flat.find("enum CommandMode"), std::string::npos);
  EXPECT_EQ(flat.find("struct RobotState"), std::string::npos) << "only what JointCommand needs";
  EXPECT_NE(idl.Flattened("toehold::msg::ServiceStatus").find("@key string<32> service;"), std::string::npos);
}

TEST(IdlSchema, ColumnsFlattenStructsAndArrays) {
  const auto cols = IdlSchema::Builtin().Columns("toehold::msg::RobotState");
  EXPECT_EQ(cols.front(), "header.tick");
  EXPECT_NE(std::find(cols.begin(), cols.end(), "q[25]"), cols.end());
  EXPECT_NE(std::find(cols.begin(), cols.end(), "feet[1].sole_wrench.force.z"), cols.end());
  EXPECT_EQ(cols.size(), 3u + 1 + 3 * 26 + 10 + 2 * (4 + 6));
}

// Serialize with Cyclone's own encoder, decode with the IDL reader.
TEST(IdlSchema, DecodesCycloneSerializedSamples) {
  toehold_msg_JointCommand cmd;
  testkit::FillSample(cmd, 3);
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 1);
  dds_stream_write(&os, reinterpret_cast<const char*>(&cmd), toehold_msg_JointCommand_desc.m_ops);
  std::string cdr("\x00\x01\x00\x00", 4);
  cdr.append(reinterpret_cast<const char*>(os.m_buffer), os.m_index);
  dds_ostream_fini(&os);
  const auto& idl = IdlSchema::Builtin();
  const auto cols = idl.Columns("toehold::msg::JointCommand");
  const auto vals = idl.Decode("toehold::msg::JointCommand", cdr);
  ASSERT_EQ(cols.size(), vals.size());
  auto value = [&](const std::string& c) {
    return vals[static_cast<size_t>(std::find(cols.begin(), cols.end(), c) - cols.begin())];
  };
  EXPECT_EQ(value("header.tick"), std::to_string(cmd.header.tick));
  EXPECT_EQ(value("joint_name_hash"), std::to_string(cmd.joint_name_hash));
  EXPECT_DOUBLE_EQ(std::stod(value("tau[17]")), cmd.tau[17]);
  EXPECT_DOUBLE_EQ(std::stod(value("damping")), cmd.damping);
  const char* modes[] = {"COMMAND_OFF", "COMMAND_TORQUE", "COMMAND_DAMPING"};
  EXPECT_EQ(value("mode"), modes[cmd.mode]);
  EXPECT_THROW(idl.Decode("toehold::msg::JointCommand", cdr.substr(0, 40)), IdlError);
}

TEST(IdlSchema, RefusesWhatItCannotRead) {
  EXPECT_THROW(IdlSchema::Parse("module m { struct S { Unknown x; }; };"), IdlError);
  EXPECT_THROW(IdlSchema::Parse("module m { struct S { double x; };"), IdlError);
  try {
    IdlSchema::Parse("module m {\n typedef double D;\n};", "t.idl");
    FAIL();
  } catch (const IdlError& e) {
    EXPECT_NE(std::string(e.what()).find("t.idl:2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace toehold::services
