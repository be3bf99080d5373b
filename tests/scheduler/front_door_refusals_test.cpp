// Each of these is refused with a clear error while the scheduler goes on
// serving the others: a malformed protobuf, another protocol version, an
// oversized message, bad XML, a dataset path out of the data root, an
// unknown client key; and a retried submit is one job.
#include <gtest/gtest.h>

#include <zmq.hpp>

#include "proto/curve_keys.h"
#include "proto/wire.h"
#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/front_door_jobs.h"

using namespace farmtest;
namespace pb = volfarm::wire;

namespace {

// A raw client of the wire: what farm-client would never send.
class RawClient {
 public:
  RawClient(const Farm& farm, const std::string& who)
      : socket_(context_, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    wire::makeCurveClient(socket_, wire::readPublicKey((farm.keys / "server.pub").string()),
                          wire::readKeyPair((farm.dir / who).string(), "client"));
    socket_.connect(farm.endpoint);
  }
  // Sends raw bytes; the reply, or nullopt after `seconds`.
  std::optional<pb::ServerReply> ask(const std::string& bytes, double seconds = 10) {
    socket_.send(zmq::buffer(bytes), zmq::send_flags::none);
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(int(seconds * 1000))) <= 0) return std::nullopt;
    zmq::message_t m;
    (void)socket_.recv(m);
    pb::ServerReply r;
    if (!r.ParseFromArray(m.data(), int(m.size()))) return std::nullopt;
    return r;
  }
  std::optional<pb::ServerReply> ask(pb::ClientRequest r) {
    if (r.protocol_version() == 0) r.set_protocol_version(wire::kProtocolVersion);
    return ask(wire::encode(r));
  }

 private:
  zmq::context_t context_{1};
  zmq::socket_t socket_;
};

pb::ClientRequest submitOf(const std::string& xml, const std::string& requestId = "") {
  pb::ClientRequest r;
  r.set_request_id(42);
  r.mutable_submit()->set_job_xml(xml);
  r.mutable_submit()->set_file_name("raw.xml");
  r.mutable_submit()->set_client_request_id(requestId);
  return r;
}

// The scheduler still answers a well-formed request of a known client.
void expectStillServing(Farm& farm) {
  const Outcome list = farm.client({"list"}, "bob");
  EXPECT_EQ(list.exitCode, 0) << list.err;
  EXPECT_TRUE(farm.schedulerRunning());
}

}  // namespace

TEST(FrontDoorRefusals, BadMessagesGetClearErrorsAndTheServerGoesOn) {
  Farm farm("refusals", {"--max-message-bytes", "65536"});
  farm.start();
  RawClient raw(farm, "alice");

  const auto junk = raw.ask(std::string("\x0a\xff\xff\xff\xff\x0f not protobuf", 20));
  ASSERT_TRUE(junk);
  EXPECT_EQ(junk->error().code(), pb::Error::BAD_MESSAGE);
  EXPECT_NE(junk->error().message().find("malformed request"), std::string::npos) << junk->error().message();
  expectStillServing(farm);

  pb::ClientRequest future;
  future.set_protocol_version(wire::kProtocolVersion + 1);
  future.mutable_list();
  const auto version = raw.ask(future);
  ASSERT_TRUE(version);
  EXPECT_EQ(version->error().code(), pb::Error::BAD_VERSION);
  EXPECT_NE(version->error().message().find("version " + std::to_string(wire::kProtocolVersion + 1)),
            std::string::npos);
  expectStillServing(farm);

  const auto big = raw.ask(submitOf(std::string(100000, ' ') + smallImage()));
  ASSERT_TRUE(big);
  EXPECT_EQ(big->error().code(), pb::Error::TOO_LARGE);
  EXPECT_NE(big->error().message().find("over the limit of 65536 bytes"), std::string::npos) << big->error().message();
  expectStillServing(farm);

  // Bad XML sent around farm-client's own check: the server parses again.
  const auto xml = raw.ask(submitOf("<job kind=\"video\">\n  <datset/>\n</job>\n"));
  ASSERT_TRUE(xml);
  EXPECT_EQ(xml->error().code(), pb::Error::BAD_JOB);
  EXPECT_EQ(xml->error().message().rfind("raw.xml:2: ", 0), 0u) << xml->error().message();
  expectStillServing(farm);

  // A dataset out of the data root.
  const auto out = raw.ask(submitOf(
      "<job kind=\"image\">\n  <dataset source=\"vdb\" path=\"../../etc/passwd\"/>\n  <keyframe/>\n</job>\n"));
  ASSERT_TRUE(out);
  EXPECT_EQ(out->error().code(), pb::Error::BAD_JOB);
  EXPECT_NE(out->error().message().find("raw.xml:2: dataset path '../../etc/passwd' steps out with '..'"),
            std::string::npos)
      << out->error().message();
  expectStillServing(farm);

  pb::ClientRequest empty;
  empty.set_request_id(7);
  const auto nobody = raw.ask(empty);
  ASSERT_TRUE(nobody);
  EXPECT_EQ(nobody->error().code(), pb::Error::BAD_MESSAGE);
  EXPECT_EQ(nobody->request_id(), 7u);

  // None of it reached the queue.
  const Outcome list = farm.client({"list", "--all"});
  EXPECT_EQ(std::count(list.out.begin(), list.out.end(), '\n'), 1) << list.out;
}

TEST(FrontDoorRefusals, FarmClientChecksTheJobBeforeSending) {
  Farm farm("client-check");
  farm.start();
  const fs::path job = farm.dir / "bad.xml";
  writeFile(job, "<job kind=\"video\">\n  <dataset source=\"gen:taylor-green\"/>\n  <video width=\"63\"/>\n</job>\n");
  const Outcome r = farm.client({"submit", job.string()});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find(job.string() + ":3: "), std::string::npos) << r.err;
  writeFile(job, "<job kind=\"image\">\n  <dataset source=\"vdb\" path=\"/data/scan.vdb\"/>\n  <keyframe/>\n</job>\n");
  const Outcome abs = farm.client({"submit", job.string()});
  EXPECT_EQ(abs.exitCode, 2);
  EXPECT_NE(abs.err.find("absolute"), std::string::npos) << abs.err;
  EXPECT_EQ(farm.schedulerLog().find("submit"), std::string::npos) << "nothing was sent";
}

TEST(FrontDoorRefusals, AnUnknownClientIsRefusedAndOthersAreServed) {
  Farm farm("auth");
  farm.start();
  const Outcome mallory = farm.client({"list"}, "mallory");
  EXPECT_EQ(mallory.exitCode, 4);
  EXPECT_NE(mallory.err.find("refused this client's key"), std::string::npos) << mallory.err;
  EXPECT_LT(mallory.seconds, 15) << "refused at the handshake, not by a timeout";
  // Plain text against CURVE: a failed handshake, said as such.
  const Outcome plain = run({program("client/farm-client"), "--server", farm.endpoint, "--insecure", "--timeout", "5", "list"});
  EXPECT_EQ(plain.exitCode, 4);
  EXPECT_NE(plain.err.find("farm-client: error:"), std::string::npos) << plain.err;
  expectStillServing(farm);
  EXPECT_NE(farm.schedulerLog().find("is not allowed"), std::string::npos);
}

TEST(FrontDoorRefusals, ARetriedSubmitRunsOnce) {
  Farm farm("retry");
  farm.start();
  RawClient raw(farm, "alice");
  const auto first = raw.ask(submitOf(smallImage(), "same-request"));
  const auto again = raw.ask(submitOf(smallImage(), "same-request"));
  ASSERT_TRUE(first && again);
  ASSERT_TRUE(first->has_submitted()) << first->DebugString();
  EXPECT_EQ(first->submitted().job_id(), again->submitted().job_id());
  EXPECT_FALSE(first->submitted().duplicate());
  EXPECT_TRUE(again->submitted().duplicate());
  const Outcome list = farm.client({"list"});
  EXPECT_EQ(std::count(list.out.begin(), list.out.end(), '\n'), 2) << list.out;
}

TEST(FrontDoorRefusals, LimitsPerClient) {
  Farm farm("limits", {"--max-queued-per-client", "1", "--max-frames", "40", "--ranks", "1"});
  farm.start();
  farm.submit(smallVideo(3));
  const fs::path job = farm.dir / "second.xml";
  writeFile(job, smallImage());
  const Outcome second = farm.client({"submit", job.string()});
  EXPECT_EQ(second.exitCode, 2);
  EXPECT_NE(second.err.find("the limit is 1"), std::string::npos) << second.err;
  writeFile(job, smallVideo(5));
  const Outcome longVideo = farm.client({"submit", job.string()}, "bob");
  EXPECT_EQ(longVideo.exitCode, 2);
  EXPECT_NE(longVideo.err.find("50 frames, over this server's limit of 40"), std::string::npos) << longVideo.err;
  writeFile(job, smallImage());
  EXPECT_EQ(farm.client({"submit", job.string()}, "bob").exitCode, 0) << "bob has his own limit";
}
