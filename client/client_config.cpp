#include "client/client_config.h"

#include <cstdlib>
#include <filesystem>

namespace client {

std::string defaultConfigFile() {
  if (const char* c = std::getenv("VOLFARM_CLIENT_CONFIG")) return c;
  if (const char* home = std::getenv("HOME")) {
    const std::filesystem::path p = std::filesystem::path(home) / ".config" / "volfarm" / "client.toml";
    std::error_code ec;
    if (std::filesystem::exists(p, ec)) return p.string();
  }
  return "";
}

void addClientOptions(CLI::App& app, ClientConfig& c) {
  app.add_option("--server", c.server, "the scheduler, e.g. tcp://farm.example.org:5555")->envname("VOLFARM_SERVER");
  app.add_option("--server-key", c.serverKey, "file with the scheduler's public key (its server.pub)");
  app.add_option("--key", c.key, "folder with this client's key pair (farm-client keygen DIR)");
  app.add_flag("--insecure", c.insecure, "no CURVE (only against a farm-scheduler --insecure on loopback)");
  app.add_option("--timeout", c.timeout, "seconds to wait for the server's answer");
  app.set_config("--config", defaultConfigFile(), "TOML file with server, server-key, key, insecure, timeout");
}

}  // namespace client
