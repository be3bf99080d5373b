// Output that appears whole or not at all: write to a temporary name in the
// same folder, rename over the final name on commit(). Destroyed without
// commit() (an exception, a failed rank), it removes the temporary, so no
// partial file is ever left under an output name.
#pragma once

#include <string>

namespace farm {

class AtomicFile {
 public:
  explicit AtomicFile(std::string finalPath);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& tempPath() const { return temp_; }
  const std::string& finalPath() const { return final_; }
  void commit();  // throws std::runtime_error if the rename fails

 private:
  std::string final_, temp_;
  bool committed_ = false;
};

}  // namespace farm
