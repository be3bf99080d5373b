// The wire's common checks and helpers: decoding refuses oversized,
// malformed and other-version messages in words; key files; SHA-256; the
// shell words of a Slurm batch script.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "proto/curve_keys.h"
#include "proto/file_digest.h"
#include "proto/wire.h"
#include "scheduler/slurm_launcher.h"

namespace pb = volfarm::wire;
namespace fs = std::filesystem;

TEST(Wire, DecodingRefusesWhatIsNotThisProtocol) {
  pb::ClientRequest r;
  r.set_protocol_version(wire::kProtocolVersion);
  r.mutable_status()->set_job_id("7");
  const std::string good = wire::encode(r);
  pb::ClientRequest out;
  EXPECT_FALSE(wire::decode(good.data(), good.size(), 1024, out));
  EXPECT_EQ(out.status().job_id(), "7");

  const auto tooLarge = wire::decode(good.data(), good.size(), 4, out);
  ASSERT_TRUE(tooLarge);
  EXPECT_EQ(tooLarge->code, pb::Error::TOO_LARGE);

  const std::string junk = "\xff\xff\xff\xff garbage";
  const auto malformed = wire::decode(junk.data(), junk.size(), 1024, out);
  ASSERT_TRUE(malformed);
  EXPECT_EQ(malformed->code, pb::Error::BAD_MESSAGE);
  EXPECT_NE(malformed->message.find("malformed request"), std::string::npos) << malformed->message;

  const auto empty = wire::decode("", 0, 1024, out);  // parses, but carries no version
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->code, pb::Error::BAD_MESSAGE);

  r.set_protocol_version(7);
  const std::string future = wire::encode(r);
  const auto version = wire::decode(future.data(), future.size(), 1024, out);
  ASSERT_TRUE(version);
  EXPECT_EQ(version->code, pb::Error::BAD_VERSION);
  EXPECT_NE(version->message.find("version 7"), std::string::npos) << version->message;
}

TEST(Wire, KeyFilesRoundTripAndAreNeverOverwritten) {
  const fs::path dir = fs::temp_directory_path() / ("volfarm-keys-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const wire::CurveKeyPair k = wire::generateCurveKeyPair();
  EXPECT_TRUE(wire::isZ85Key(k.publicKey));
  wire::writeKeyPair(dir.string(), "server", k);
  struct stat st{};
  ASSERT_EQ(::stat((dir / "server.key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const wire::CurveKeyPair back = wire::readKeyPair(dir.string(), "server");
  EXPECT_EQ(back.publicKey, k.publicKey);
  EXPECT_EQ(back.secretKey, k.secretKey);
  EXPECT_EQ(wire::readPublicKey((dir / "server.pub").string()), k.publicKey);
  EXPECT_THROW(wire::writeKeyPair(dir.string(), "server", wire::generateCurveKeyPair()), std::runtime_error);
  fs::create_directories(dir / "clients");
  fs::copy_file(dir / "server.pub", dir / "clients" / "alice.pub");
  std::ofstream(dir / "clients" / "notes.txt") << "ignored";
  const auto allowed = wire::readAllowedKeys((dir / "clients").string());
  ASSERT_EQ(allowed.size(), 1u);
  EXPECT_EQ(allowed.at(k.publicKey), "alice");
  std::ofstream(dir / "bad.pub") << "# comment\nshort\n";
  EXPECT_THROW(wire::readPublicKey((dir / "bad.pub").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST(Wire, Sha256OfKnownText) {
  EXPECT_EQ(wire::sha256Hex("abc", 3), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const fs::path f = fs::temp_directory_path() / ("volfarm-sha-" + std::to_string(::getpid()));
  std::ofstream(f) << "abc";
  EXPECT_EQ(wire::sha256File(f.string()), wire::sha256Hex("abc", 3));
  fs::remove(f);
}

TEST(SlurmLauncher, TheBatchScriptQuotesEveryWord) {
  EXPECT_EQ(scheduler::shellQuote("plain-word_1.xml"), "plain-word_1.xml");
  EXPECT_EQ(scheduler::shellQuote("it's here"), "'it'\\''s here'");
  EXPECT_EQ(scheduler::shellQuote(""), "''");
  scheduler::SlurmLauncher slurm;
  scheduler::LaunchSpec spec;
  spec.name = "volfarm-3-1";
  spec.ranks = 4;
  spec.threadsPerRank = 2;
  spec.logPath = "/out/3/tasks/task-1.log";
  spec.argv = {"/usr/bin/farm-render", "/out/3/job.xml", "-o", "/out/3/a b.mkv"};
  const std::string script = slurm.batchScript(spec);
  EXPECT_NE(script.find("#SBATCH --ntasks=4\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=2\n"), std::string::npos) << script;
  EXPECT_NE(script.find("exec srun --mpi=pmix /usr/bin/farm-render /out/3/job.xml -o '/out/3/a b.mkv' --threads 2\n"),
            std::string::npos)
      << script;  EXPECT_EQ(script.find("--time"), std::string::npos) << "no limit asked: the partition's default";
  spec.timeLimitSeconds = 61;  // a session's allocation (--session-max-hold): minutes, rounded up
  EXPECT_NE(slurm.batchScript(spec).find("#SBATCH --time=2\n"), std::string::npos) << slurm.batchScript(spec);
}

// A session's ranks on each node come from Slurm's record of its allocation
// (`scontrol -d -o show job`, as Slurm 22.05 prints it; the cluster test
// SlurmSessionsOnNodes.ASessionsRanksOnEachNodeAreSlurmsRecord checks it
// against where the ranks run).
TEST(SlurmLauncher, TheRanksPerNodeAreTheAllocationsCpusThere) {
  const auto expand = [](const std::string& list) {
    return list == "node[2-3]" ? std::vector<std::string>{"node2", "node3"} : std::vector<std::string>{list};
  };
  const std::string three =
      "JobId=7 JobName=volfarm-session-1 JobState=RUNNING NodeList=node[1-2] BatchHost=node1 NumNodes=2 NumCPUs=3 "
      "NumTasks=3 CPUs/Task=1 ReqB:S:C:T=0:0:*:* TRES=cpu=3,node=2,billing=3 Socks/Node=* NtasksPerN:B:S:C=0:0:*:* "
      "CoreSpec=*   JOB_GRES=(null)     Nodes=node1 CPU_IDs=1 Mem=0 GRES=     Nodes=node2 CPU_IDs=0-1 Mem=0 GRES= "
      "MinCPUsNode=1 MinMemoryNode=0 ExcNodeList=(null) Command=(null)\n";
  EXPECT_EQ(scheduler::ranksPerNodeOf(three, expand), (std::map<std::string, int>{{"node1", 1}, {"node2", 2}}));
  // Nodes with the same CPUs share a line; two CPUs a rank; CPU lists with gaps.
  const std::string four = "NumTasks=4 CPUs/Task=2 Nodes=node[2-3] CPU_IDs=0-3 Mem=0 GRES= Nodes=node4 CPU_IDs=0,2-3 Mem=0\n";
  EXPECT_EQ(scheduler::ranksPerNodeOf(four, expand), (std::map<std::string, int>{{"node2", 2}, {"node3", 2}}));
  const std::string gaps = "NumTasks=3 CPUs/Task=1 Nodes=node4 CPU_IDs=0,2-3 Mem=0\n";
  EXPECT_EQ(scheduler::ranksPerNodeOf(gaps, expand), (std::map<std::string, int>{{"node4", 3}}));
  // Not placed yet: no details.
  EXPECT_TRUE(scheduler::ranksPerNodeOf("JobId=8 JobState=PENDING NodeList=(null) NumTasks=2 CPUs/Task=1\n", expand).empty());
}
