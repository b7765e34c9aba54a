// The floor under the server's frame rate on a host: how many small writes a second one core
// makes to 1,000 loopback TCP sockets (TCP_NODELAY, as the server's), read by an epoll loop on
// another core. No Rust, no tokio, no WebSocket: what the kernel alone costs a frame.
// docs/server.md "Load" quotes it.
//
//   cc -O2 benches/host/loopback_write.c -o /tmp/loopback_write && /tmp/loopback_write 200
//
// Argument: the message size in bytes (default 200, about a compact frame). Writer on core 0,
// reader on core 1; 5 s of writing.
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

enum { SOCKETS = 1000, SECONDS = 5 };

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + t.tv_nsec * 1e-9;
}

static void pin(int core) {
  cpu_set_t s;
  CPU_ZERO(&s);
  CPU_SET(core, &s);
  sched_setaffinity(0, sizeof s, &s);
}

static void read_all(const int *clients) {
  pin(1);
  int ep = epoll_create1(0);
  for (int i = 0; i < SOCKETS; i++) {
    fcntl(clients[i], F_SETFL, O_NONBLOCK);
    struct epoll_event e = {.events = EPOLLIN, .data.u32 = (unsigned)i};
    epoll_ctl(ep, EPOLL_CTL_ADD, clients[i], &e);
  }
  static char buf[65536];
  struct epoll_event ev[256];
  for (;;) {
    int n = epoll_wait(ep, ev, 256, 1000);
    if (n <= 0) exit(0);
    for (int k = 0; k < n; k++)
      while (read(clients[ev[k].data.u32], buf, sizeof buf) > 0) {
      }
  }
}

int main(int argc, char **argv) {
  int size = argc > 1 ? atoi(argv[1]) : 200;
  if (size < 1 || size > 65536) size = 200;
  int one = 1;
  int listener = socket(AF_INET, SOCK_STREAM, 0);
  setsockopt(listener, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  struct sockaddr_in a = {.sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
  if (bind(listener, (void *)&a, sizeof a) || listen(listener, SOCKETS)) return perror("bind"), 1;
  socklen_t len = sizeof a;
  getsockname(listener, (void *)&a, &len);
  static int clients[SOCKETS], servers[SOCKETS];
  for (int i = 0; i < SOCKETS; i++) {
    clients[i] = socket(AF_INET, SOCK_STREAM, 0);
    if (connect(clients[i], (void *)&a, sizeof a)) return perror("connect"), 1;
    servers[i] = accept(listener, 0, 0);
    setsockopt(servers[i], IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  pid_t reader = fork();
  if (reader == 0) read_all(clients);
  pin(0);
  static char message[65536];
  memset(message, 'x', sizeof message);
  long writes = 0;
  double start = now();
  while (now() - start < SECONDS)
    for (int i = 0; i < SOCKETS; i++)
      if (write(servers[i], message, size) > 0) writes++;
  double t = now() - start;
  printf("%d-byte writes to %d loopback sockets: %.0f/s, %.2f us a write\n", size, SOCKETS,
         writes / t, t / writes * 1e6);
  waitpid(reader, 0, 0);
  return 0;
}
