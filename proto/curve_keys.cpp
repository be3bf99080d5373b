#include "proto/curve_keys.h"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace wire {

namespace fs = std::filesystem;

namespace {

constexpr char kPublicComment[] = "# volfarm CURVE public key (Z85)";
constexpr char kSecretComment[] = "# volfarm CURVE secret key (Z85): keep it private";

// The first line that is not a comment or blank.
std::string readKeyLine(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot read the key file");
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (!isZ85Key(line)) throw std::runtime_error(file + ": not a CURVE key (40 Z85 characters expected)");
    return line;
  }
  throw std::runtime_error(file + ": no key in the file");
}

void writeNew(const fs::path& file, const std::string& comment, const std::string& key, mode_t mode) {
  if (fs::exists(file)) throw std::runtime_error(file.string() + " exists: not overwriting a key");
  {
    std::ofstream out(file);
    if (!out) throw std::runtime_error(file.string() + ": cannot write");
    out << comment << "\n" << key << "\n";
    if (!out.flush()) throw std::runtime_error(file.string() + ": cannot write");
  }
  if (::chmod(file.c_str(), mode) != 0) throw std::runtime_error(file.string() + ": cannot set its mode");
}

}  // namespace

bool isZ85Key(const std::string& key) {
  if (key.size() != 40) return false;
  static const std::string alphabet =
      "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
  return key.find_first_not_of(alphabet) == std::string::npos;
}

CurveKeyPair generateCurveKeyPair() {
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0) throw std::runtime_error("this ZeroMQ has no CURVE support");
  return {pub, sec};
}

void writeKeyPair(const std::string& dir, const std::string& name, const CurveKeyPair& keys) {
  fs::create_directories(dir);
  ::chmod(dir.c_str(), 0700);
  const fs::path sec = fs::path(dir) / (name + ".key"), pub = fs::path(dir) / (name + ".pub");
  if (fs::exists(sec) || fs::exists(pub))
    throw std::runtime_error("keys exist in " + dir + " (" + name + ".key/.pub): not overwriting them");
  writeNew(sec, kSecretComment, keys.secretKey, 0600);
  writeNew(pub, kPublicComment, keys.publicKey, 0644);
}

CurveKeyPair readKeyPair(const std::string& dir, const std::string& name) {
  const std::string file = (fs::path(dir) / (name + ".key")).string();
  CurveKeyPair k;
  k.secretKey = readKeyLine(file);
  char pub[41];
  if (zmq_curve_public(pub, k.secretKey.c_str()) != 0) throw std::runtime_error(file + ": not a CURVE secret key");
  k.publicKey = pub;
  return k;
}

std::string readPublicKey(const std::string& file) { return readKeyLine(file); }

std::map<std::string, std::string> readAllowedKeys(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(dir + ": no folder of allowed client keys");
  std::map<std::string, std::string> keys;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".pub") continue;
    keys[readKeyLine(e.path().string())] = e.path().stem().string();
  }
  return keys;
}

void makeCurveServer(zmq::socket_t& socket, const CurveKeyPair& keys, const std::string& zapDomain) {
  socket.set(zmq::sockopt::curve_server, 1);
  socket.set(zmq::sockopt::curve_secretkey, keys.secretKey);
  socket.set(zmq::sockopt::zap_domain, zapDomain);
}

void makeCurveClient(zmq::socket_t& socket, const std::string& serverPublicKey, const CurveKeyPair& mine) {
  socket.set(zmq::sockopt::curve_serverkey, serverPublicKey);
  socket.set(zmq::sockopt::curve_publickey, mine.publicKey);
  socket.set(zmq::sockopt::curve_secretkey, mine.secretKey);
}

}  // namespace wire
