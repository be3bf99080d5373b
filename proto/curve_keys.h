// CURVE key pairs in files, and the socket options that turn CURVE on.
//
// Files: NAME.pub holds the Z85 public key, NAME.key the Z85 secret key (mode
// 0600), each after one comment line. A folder of allowed client keys holds
// one NAME.pub per client; NAME is the client's name in the farm (the owner
// of its jobs).
#pragma once

#include <map>
#include <string>

#include <zmq.hpp>

namespace wire {

struct CurveKeyPair {
  std::string publicKey, secretKey;  // Z85, 40 characters each
};

CurveKeyPair generateCurveKeyPair();

// Writes DIR/NAME.key and DIR/NAME.pub (creating DIR, mode 0700). Refuses to
// overwrite either: a key in use must not be replaced by accident.
void writeKeyPair(const std::string& dir, const std::string& name, const CurveKeyPair& keys);
// Reads DIR/NAME.key; the public key is derived from the secret one.
CurveKeyPair readKeyPair(const std::string& dir, const std::string& name);
std::string readPublicKey(const std::string& file);
// Public key -> name, for every *.pub in `dir` (an absent folder is an error).
std::map<std::string, std::string> readAllowedKeys(const std::string& dir);
bool isZ85Key(const std::string& key);

// CURVE server: clients must know `keys.publicKey`; the ZAP handler of the
// socket's context (zap_domain) decides who may connect.
void makeCurveServer(zmq::socket_t& socket, const CurveKeyPair& keys, const std::string& zapDomain);
void makeCurveClient(zmq::socket_t& socket, const std::string& serverPublicKey, const CurveKeyPair& mine);

}  // namespace wire
