/* Processes and the private network for the demo and the end-to-end tests. */
#define _GNU_SOURCE
#include "hc_sim_session.h"
#include "hc_clock.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <net/if.h>
#include <net/route.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static int write_file(const char *path, const char *text)
{
	int fd = open(path, O_WRONLY | O_CLOEXEC), rc = 0;
	size_t len = strlen(text);

	if (fd < 0)
		return -errno;
	if (write(fd, text, len) != (ssize_t)len)
		rc = -errno;
	close(fd);
	return rc;
}

int hc_sim_private_net(struct hc_error *err)
{
	uid_t uid = getuid();
	gid_t gid = getgid();
	struct ifreq ifr;
	struct rtentry rt;
	struct sockaddr_in *sin;
	char map[64];
	int fd, rc;

	if (unshare(CLONE_NEWNET) < 0) { /* root may; others need a user namespace first */
		if (unshare(CLONE_NEWUSER | CLONE_NEWNET) < 0)
			return hc_error_set(err, -errno,
					    "cannot make a private network namespace: unshare: %s",
					    strerror(errno));
		snprintf(map, sizeof(map), "0 %u 1", (unsigned)uid);
		rc = write_file("/proc/self/setgroups", "deny");
		if (rc == 0 || rc == -ENOENT)
			rc = write_file("/proc/self/uid_map", map);
		snprintf(map, sizeof(map), "0 %u 1", (unsigned)gid);
		if (rc == 0)
			rc = write_file("/proc/self/gid_map", map);
		if (rc < 0)
			return hc_error_set(err, rc, "user namespace id maps: %s", strerror(-rc));
	}
	fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return hc_error_set(err, -errno, "socket: %s", strerror(errno));
	memset(&ifr, 0, sizeof(ifr));
	snprintf(ifr.ifr_name, sizeof(ifr.ifr_name), "lo");
	rc = ioctl(fd, SIOCGIFFLAGS, &ifr);
	ifr.ifr_flags |= IFF_UP | IFF_RUNNING;
	if (rc == 0)
		rc = ioctl(fd, SIOCSIFFLAGS, &ifr);
	if (rc < 0) {
		rc = -errno;
		close(fd);
		return hc_error_set(err, rc, "bringing lo up: %s", strerror(-rc));
	}
	memset(&rt, 0, sizeof(rt));
	sin = (struct sockaddr_in *)&rt.rt_dst;
	sin->sin_family = AF_INET;
	sin->sin_addr.s_addr = htonl(0xe0000000u); /* 224.0.0.0/4 */
	sin = (struct sockaddr_in *)&rt.rt_genmask;
	sin->sin_family = AF_INET;
	sin->sin_addr.s_addr = htonl(0xf0000000u);
	rt.rt_flags = RTF_UP;
	rt.rt_dev = (char *)"lo";
	if (ioctl(fd, SIOCADDRT, &rt) < 0 && errno != EEXIST) {
		rc = -errno;
		close(fd);
		return hc_error_set(err, rc, "multicast route on lo: %s", strerror(-rc));
	}
	close(fd);
	return 0;
}

static int pidfd_of(pid_t pid)
{
#ifdef SYS_pidfd_open
	return (int)syscall(SYS_pidfd_open, pid, 0);
#else
	(void)pid;
	errno = ENOSYS;
	return -1;
#endif
}

int hc_proc_start(struct hc_proc *p, const char *name, char *const argv[], int log_fd,
		  enum hc_proc_ready ready, const char *dir, struct hc_error *err)
{
	char *args[64], fdbuf[16];
	int pipefd[2] = {-1, -1}, n, rc;
	pid_t pid;

	memset(p, 0, sizeof(*p));
	p->ready_fd = -1;
	snprintf(p->name, sizeof(p->name), "%s", name);
	for (n = 0; argv[n] && n < 60; n++)
		args[n] = argv[n];
	if (ready == HC_PROC_READY_FD) {
		if (pipe2(pipefd, O_CLOEXEC) < 0)
			return hc_error_set(err, -errno, "%s: pipe: %s", name, strerror(errno));
		args[n++] = (char *)"--ready-fd";
		args[n++] = fdbuf;
		p->ready_fd = pipefd[0];
	} else if (ready == HC_PROC_READY_NOTIFY) {
		/* an abstract socket ("@name", which sd_notify understands): no file, so it works
		 * on file systems that cannot hold sockets (9p, some overlays); it lives in this
		 * network namespace, where the child is too */
		struct sockaddr_un sa = {.sun_family = AF_UNIX};
		int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
		static unsigned counter;
		socklen_t len;

		(void)dir;
		snprintf(p->notify_path, sizeof(p->notify_path), "@headcal-%d-%u-%s", (int)getpid(),
			 counter++, name);
		if (fd < 0)
			return hc_error_set(err, -errno, "%s: socket: %s", name, strerror(errno));
		len = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + strlen(p->notify_path));
		memcpy(sa.sun_path + 1, p->notify_path + 1, strlen(p->notify_path) - 1);
		if (bind(fd, (struct sockaddr *)&sa, len) < 0) {
			rc = -errno;
			close(fd);
			return hc_error_set(err, rc, "%s: bind %s: %s", name, p->notify_path,
					    strerror(-rc));
		}
		p->ready_fd = fd;
	}
	args[n] = NULL;
	pid = fork();
	if (pid < 0) {
		rc = -errno;
		if (pipefd[1] >= 0)
			close(pipefd[1]);
		return hc_error_set(err, rc, "%s: fork: %s", name, strerror(-rc));
	}
	if (pid == 0) {
		sigset_t none;

		/* the child dies with its parent, whatever way the parent goes */
		prctl(PR_SET_PDEATHSIG, SIGTERM);
		sigemptyset(&none);
		sigprocmask(SIG_SETMASK, &none, NULL);
		if (log_fd >= 0) {
			dup2(log_fd, STDOUT_FILENO);
			dup2(log_fd, STDERR_FILENO);
		}
		if (ready == HC_PROC_READY_FD) {
			int w = dup(pipefd[1]); /* without O_CLOEXEC */
			snprintf(fdbuf, sizeof(fdbuf), "%d", w);
		} else if (ready == HC_PROC_READY_NOTIFY) {
			setenv("NOTIFY_SOCKET", p->notify_path, 1);
		} else {
			unsetenv("NOTIFY_SOCKET");
		}
		execv(args[0], args);
		fprintf(stderr, "%s: exec %s: %s\n", name, args[0], strerror(errno));
		_exit(127);
	}
	if (pipefd[1] >= 0)
		close(pipefd[1]);
	p->pid = pid;
	return 0;
}

int hc_proc_reap(struct hc_proc *p)
{
	int st;

	if (p->pid <= 0)
		return 1;
	if (waitpid(p->pid, &st, WNOHANG) == p->pid) {
		p->status = st;
		p->pid = 0;
		return 1;
	}
	return 0;
}

int hc_proc_wait_ready(struct hc_proc *p, int timeout_ms, int stop_fd, struct hc_error *err)
{
	int64_t end = hc_clock_mono_ns() / 1000000 + timeout_ms;
	int pfd_child = p->pid > 0 ? pidfd_of(p->pid) : -1, rc = -ETIMEDOUT;

	for (;;) {
		struct pollfd pfd[3] = {{.fd = p->ready_fd, .events = POLLIN},
					{.fd = pfd_child, .events = POLLIN},
					{.fd = stop_fd, .events = POLLIN}};
		int64_t left = end - hc_clock_mono_ns() / 1000000;
		char buf[4096];
		ssize_t k;

		if (hc_proc_reap(p)) {
			rc = hc_error_set(err, -ECHILD, "%s exited before it was ready (status %d)",
					  p->name,
					  WIFEXITED(p->status) ? WEXITSTATUS(p->status)
							       : 128 + WTERMSIG(p->status));
			break;
		}
		if (left <= 0) {
			rc = hc_error_set(err, -ETIMEDOUT, "%s was not ready within %d ms", p->name,
					  timeout_ms);
			break;
		}
		/* without a pidfd, look at the child every 100 ms */
		if (poll(pfd, 3, pfd_child < 0 && left > 100 ? 100 : (int)left) < 0 &&
		    errno != EINTR) {
			rc = hc_error_set(err, -errno, "poll: %s", strerror(errno));
			break;
		}
		if (pfd[2].revents & POLLIN) {
			rc = -EINTR;
			break;
		}
		if (pfd[0].revents & (POLLIN | POLLHUP)) {
			k = read(p->ready_fd, buf, sizeof(buf) - 1);
			if (k > 0) {
				buf[k] = '\0';
				if (strstr(buf, "READY=1")) {
					rc = 0;
					break;
				}
				continue; /* STATUS= and the like: read on */
			} else if (k == 0 && p->notify_path[0] == '\0') {
				/* the pipe closed without READY=1: it is exiting */
				close(p->ready_fd);
				p->ready_fd = -1;
			}
		}
	}
	if (pfd_child >= 0)
		close(pfd_child);
	if (rc == 0 && p->ready_fd >= 0) {
		/* Nobody reads it from now on: close it, or the child's later notifications
		 * (STATUS= on every state change) fill its queue and sd_notify() blocks the child.
		 */
		close(p->ready_fd);
		p->ready_fd = -1;
		p->notify_path[0] = '\0';
	}
	return rc;
}

int hc_proc_stop(struct hc_proc *p, int timeout_ms)
{
	int st = 0, pidfd;

	if (p->ready_fd >= 0) {
		close(p->ready_fd);
		p->ready_fd = -1;
	}
	p->notify_path[0] = '\0';
	if (p->pid <= 0) /* exited already (status kept), or never started */
		return p->name[0] ? (WIFEXITED(p->status) ? WEXITSTATUS(p->status)
							  : 128 + WTERMSIG(p->status))
				  : -1;
	pidfd = pidfd_of(p->pid);
	kill(p->pid, SIGTERM);
	if (pidfd >= 0) {
		struct pollfd pfd = {.fd = pidfd, .events = POLLIN};
		if (poll(&pfd, 1, timeout_ms) == 0)
			kill(p->pid, SIGKILL);
		close(pidfd);
	} else {
		int64_t end = hc_clock_mono_ns() / 1000000 + timeout_ms;
		while (!hc_proc_reap(p) && hc_clock_mono_ns() / 1000000 < end)
			poll(NULL, 0, 20);
		if (p->pid > 0)
			kill(p->pid, SIGKILL);
	}
	if (p->pid > 0) {
		while (waitpid(p->pid, &st, 0) < 0 && errno == EINTR)
			;
		p->status = st;
		p->pid = 0;
	}
	return WIFEXITED(p->status) ? WEXITSTATUS(p->status) : 128 + WTERMSIG(p->status);
}

int hc_proc_find(const char *name, const char *installed_dir, char *out, size_t len)
{
	char self[PATH_MAX];
	ssize_t k = readlink("/proc/self/exe", self, sizeof(self) - 1);

	if (k > 0) {
		char *slash;
		self[k] = '\0';
		slash = strrchr(self, '/');
		if (slash) {
			*slash = '\0';
			if ((size_t)snprintf(out, len, "%s/%s", self, name) < len &&
			    access(out, X_OK) == 0)
				return 0;
		}
	}
	if (installed_dir && (size_t)snprintf(out, len, "%s/%s", installed_dir, name) < len &&
	    access(out, X_OK) == 0)
		return 0;
	return -ENOENT;
}
