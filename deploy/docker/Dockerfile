# hmr-fleet/fleet: one image for every process of the fleet; the command picks the process
# (deploy/docker/entrypoint.sh). Built from Debian's packages only, on hmr-fleet/bookworm-base
# (deploy/docker/make-base-image.sh: no image registry is needed). From the repository's root:
#   deploy/docker/make-base-image.sh && docker build -f deploy/docker/Dockerfile -t hmr-fleet/fleet .
# docs/deployment.md, "Docker compose".

# Build: the project's own dependency script, then a Release build of the fleet's executables.
FROM hmr-fleet/bookworm-base AS build
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --build-only && rm -rf /var/lib/apt/lists/*
COPY . /src
WORKDIR /src
# The executables' default paths point at the installed data, not at /src.
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
          -DCMAKE_INSTALL_PREFIX=/usr/local -DHMR_DATA_DIR=/usr/local/share/hmr-fleet \
 && cmake --build build -j2 --target robot_agent request_server sim_world hmr_load hmr_sim hmr_map hmrctl \
 && DESTDIR=/install cmake --install build --component fleet --strip

# Runtime: Debian's runtime packages of the libraries the executables link, and the installed files.
FROM hmr-fleet/bookworm-base
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libddsc0debian liboctomap1.9 libyaml-cpp0.7 libsqlite3-0 libcpp-httplib0.11 openssl \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin
COPY --from=build /install/ /
COPY deploy/docker/entrypoint.sh /usr/local/bin/hmr-fleet-entrypoint
# Every installed executable finds all its libraries; a service account; the server's state and
# TLS and DDS Security dirs (a named volume mounted there starts out owned by that account).
# openssl: the entrypoint's bench certificate (HMR_TLS_DIR) and DDS credentials (HMR_DDS_SECURITY_DIR).
RUN for exe in /usr/local/bin/*; do \
      [ "$exe" = /usr/local/bin/hmr-fleet-entrypoint ] && continue; \
      if ldd "$exe" | grep 'not found'; then echo "$exe: missing libraries" >&2; exit 1; fi; \
    done \
 && useradd --system --no-create-home --home-dir /var/lib/hmr-fleet --shell /usr/sbin/nologin hmr \
 && install -d -o hmr -g hmr /var/lib/hmr-fleet /var/lib/hmr-fleet-tls /var/lib/hmr-fleet-dds
USER hmr
WORKDIR /var/lib/hmr-fleet
ENV CYCLONEDDS_URI=file:///usr/local/share/hmr-fleet/cyclonedds/multicast.xml
ENTRYPOINT ["/usr/local/bin/hmr-fleet-entrypoint"]
ENV HMR_TLS_DIR=/var/lib/hmr-fleet-tls HMR_DDS_SECURITY_DIR=/var/lib/hmr-fleet-dds
CMD ["request_server", "--bind", "0.0.0.0", "--port", "8080", "--db", "/var/lib/hmr-fleet/requests.db", "--tokens", "/var/lib/hmr-fleet/tokens.db"]
