# hmr-fleet/systemd-test: Debian's systemd as PID 1 with the fleet installed as `cmake --install`
# puts it (executables, data, units), for deploy/systemd/container-test.sh. Built from Debian's
# packages only, on hmr-fleet/bookworm-base (deploy/docker/make-base-image.sh). The build context
# is a folder the test makes: this file and root/, the DESTDIR of the install; the packages' layer
# comes first, so a changed build only replaces the copy of root/.
FROM hmr-fleet/bookworm-base
# systemd and dbus (systemctl talks to PID 1 over it); the runtime libraries of the executables,
# as in deploy/docker/Dockerfile; openssl for the bench certificates and DDS credentials; curl for
# the test's HTTP requests.
RUN apt-get update \
 && apt-get install -y --no-install-recommends systemd systemd-sysv dbus \
      libddsc0debian liboctomap1.9 libyaml-cpp0.7 libsqlite3-0 libcpp-httplib0.11 openssl curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin
# What a container has no use for and would only slow the boot or fail in it.
RUN systemctl mask getty.target console-getty.service systemd-logind.service systemd-udevd.service \
      systemd-udev-trigger.service systemd-firstboot.service systemd-remount-fs.service \
      sys-kernel-config.mount sys-kernel-debug.mount sys-kernel-tracing.mount
# Last, and no RUN after it: a changed build costs one layer's copy (the test checks the libraries).
COPY root/ /
# systemd stops on SIGRTMIN+3 (docker stop), not SIGTERM.
STOPSIGNAL SIGRTMIN+3
# Mounts made shared first: in Docker's namespace / is a slave mount, which systemd in a container
# leaves as it is, and then a service's credentials (LoadCredential=, mounted by a helper process
# in a namespace of its own) never reach the service: it finds an empty directory it may not read.
CMD ["/bin/sh", "-c", "mount --make-rshared / && exec /lib/systemd/systemd"]
