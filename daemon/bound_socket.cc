#include "daemon/bound_socket.h"

#include <zmq.h>

namespace articula::daemon {

std::string ZmqError() { return zmq_strerror(zmq_errno()); }

Expected<std::unique_ptr<BoundSocket>> BoundSocket::Bind(int type, const std::string& endpoint, const std::string& who,
                                                         const std::function<void(void*)>& configure) {
  std::unique_ptr<BoundSocket> s(new BoundSocket());
  s->context_ = zmq_ctx_new();
  if (!s->context_) return Status::Error(who + ": zmq_ctx_new: " + ZmqError());
  s->socket_ = zmq_socket(s->context_, type);
  if (!s->socket_) return Status::Error(who + ": zmq_socket: " + ZmqError());
  const int linger = 0;
  zmq_setsockopt(s->socket_, ZMQ_LINGER, &linger, sizeof linger);
  if (configure) configure(s->socket_);
  if (zmq_bind(s->socket_, endpoint.c_str()) != 0)
    return Status::Error(who + ": cannot bind " + endpoint + ": " + ZmqError());
  char bound[256] = {0};
  size_t size = sizeof bound;
  zmq_getsockopt(s->socket_, ZMQ_LAST_ENDPOINT, bound, &size);
  s->endpoint_ = bound;
  return s;
}

BoundSocket::~BoundSocket() {
  if (socket_) zmq_close(socket_);
  if (context_) zmq_ctx_term(context_);
}

}  // namespace articula::daemon
