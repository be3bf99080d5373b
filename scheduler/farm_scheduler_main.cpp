// farm-scheduler: the farm's job server (docs/scheduler.md).
//   farm-scheduler --listen tcp://127.0.0.1:5555 --db queue.sqlite --data-root DATA
//                  --output-root OUT --ranks 4 --launcher local --keys KEYS
//   farm-scheduler keygen DIR      (server.key, server.pub and an empty clients/)
#include <signal.h>

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

#include "farm/core/bounded_text.h"
#include "farm/core/version.h"
#include "proto/curve_keys.h"
#include "scheduler/scheduler_server.h"
#include "scheduler/server_config.h"

int main(int argc, char** argv) {
  CLI::App app{"volfarm job server: a durable queue that splits jobs into tasks and runs them on MPI ranks"};
  app.set_version_flag("--version", farm::versionLine("farm-scheduler"));
  scheduler::ServerConfig config;
  scheduler::addServerOptions(app, config);
  std::string keyDir;
  CLI::App* keygen = app.add_subcommand("keygen", "write a server key pair and an empty allowed-clients folder");
  keygen->add_option("dir", keyDir, "folder for server.key, server.pub and clients/")->required();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(config.logLevel));
  spdlog::set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] %v");

  try {
    if (*keygen) {
      wire::writeKeyPair(keyDir, "server", wire::generateCurveKeyPair());
      std::filesystem::create_directories(std::filesystem::path(keyDir) / "clients");
      std::printf("wrote %s/server.key (secret) and %s/server.pub; put clients' NAME.pub files into %s/clients/\n",
                  keyDir.c_str(), keyDir.c_str(), keyDir.c_str());
      return 0;
    }
    scheduler::finishConfig(config, argv[0]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "farm-scheduler: error: %s\n", farm::boundedText(e.what()).c_str());
    return 2;
  }
  signal(SIGPIPE, SIG_IGN);
  struct sigaction stop{};
  stop.sa_handler = [](int) { scheduler::stopRequested() = true; };
  sigaction(SIGTERM, &stop, nullptr);
  sigaction(SIGINT, &stop, nullptr);
  try {
    return scheduler::runScheduler(config);
  } catch (const std::exception& e) {
    spdlog::critical("farm-scheduler: {}", farm::boundedText(e.what()));
    return 1;
  }
}
