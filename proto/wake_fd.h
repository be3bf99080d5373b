// Wakes a ZeroMQ poll loop from another thread: an eventfd that the loop
// polls beside its sockets ({nullptr, fd(), ZMQ_POLLIN, 0}), signal()led by
// whoever has news, drain()ed by the loop once it fired. Without an eventfd
// (fd() < 0) signal() and drain() do nothing and the loop keeps its timeout.
#pragma once

namespace wire {

class WakeFd {
 public:
  WakeFd();
  ~WakeFd();
  WakeFd(const WakeFd&) = delete;
  WakeFd& operator=(const WakeFd&) = delete;

  int fd() const { return fd_; }
  void signal();
  void drain();

 private:
  int fd_;
};

}  // namespace wire
