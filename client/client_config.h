// farm-client's settings: where the server is and how to prove who we are.
// From the command line, else a config file (--config, else
// $VOLFARM_CLIENT_CONFIG, else ~/.config/volfarm/client.toml when it exists),
// else $VOLFARM_SERVER (the server only); docs/scheduler.md lists the keys.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace client {

struct ClientConfig {
  std::string server = "tcp://127.0.0.1:5555";
  std::string serverKey;  // file with the server's public key (server.pub)
  std::string key;        // folder with client.key / client.pub
  bool insecure = false;
  double timeout = 30;    // seconds to wait for an answer
};

void addClientOptions(CLI::App& app, ClientConfig& config);
// The default config file ("" when there is none).
std::string defaultConfigFile();

}  // namespace client
