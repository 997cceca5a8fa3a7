# derivlab's container image: one image for every lab service (plant, estimators, monitor, and
# the pendulum lab's diagnosis and controller) and their healthcheck.
#
#   docker build -f docker/Dockerfile -t derivlab .        (context: the repository root)
#
# Classic builder syntax only (no BuildKit: no RUN --mount, no heredocs), so it builds with the
# legacy builder of Debian's docker.io 20.10 as well as with BuildKit elsewhere.
# Two stages: "build" has the Debian -dev packages and compiles only the lab's executables;
# the runtime stage has only the shared libraries those executables load, a non-root user, and
# no compiler.

# ---- build stage ------------------------------------------------------------------------------
FROM debian:bookworm AS build
ENV DEBIAN_FRONTEND=noninteractive

# One source of truth for the build's Debian packages: run.sh's packages=(...) list, read from
# run.sh itself, less what only the tests, the benchmarks and the plots use (tests and
# benchmarks are off here; gnuplot is a runtime package, installed in the runtime stage; clang
# builds the fuzzing tree, chromium runs the dashboard's browser test).
COPY run.sh /src/run.sh
ARG DERIVLAB_BUILD_SKIP="googletest libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox clang libclang-rt-14-dev chromium"
RUN set -e; \
    pkgs=$(bash -c 'eval "$(sed -n "/^packages=(/,/)/p" /src/run.sh)"; echo "${packages[@]}"'); \
    if [ -z "$pkgs" ]; then echo "no packages=(...) list in run.sh" >&2; exit 1; fi; \
    keep=$(for p in $pkgs; do case " $DERIVLAB_BUILD_SKIP " in *" $p "*) ;; *) echo "$p" ;; esac; done); \
    echo "build packages:" $keep; \
    apt-get update -qq; \
    apt-get install -y -qq --no-install-recommends $keep >/dev/null; \
    rm -rf /var/lib/apt/lists/*

# Only what the build reads (tests/, bench/, docker/ and deploy/ changes keep this cache).
COPY CMakeLists.txt /src/
COPY cmake/ /src/cmake/
COPY idl/ /src/idl/
COPY common/ /src/common/
COPY services/ /src/services/

# The executables the labs run (derivlab-health is the containers' healthcheck; diagnosis and
# controller are the pendulum lab's); nothing else is compiled. DERIVLAB_EXTRA_TARGETS adds more, e.g. "derivlab" for the CLI (hot swap of
# variants from a container; it roughly doubles the compile time: it holds the pendulum
# scenario and the offline studies).
ARG DERIVLAB_TARGETS="derivlab-health derivlab-plant derivlab-estimator derivlab-monitor derivlab-diagnosis derivlab-controller derivlab-recorder"
ARG DERIVLAB_EXTRA_TARGETS=""
ARG DERIVLAB_JOBS=""
RUN targets="${DERIVLAB_TARGETS} ${DERIVLAB_EXTRA_TARGETS}" \
 && cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release \
      -DDERIVLAB_BUILD_TESTS=OFF -DDERIVLAB_BUILD_BENCH=OFF >/dev/null \
 && cmake --build /build -j "${DERIVLAB_JOBS:-$(nproc)}" --target ${targets} \
 && mkdir -p /opt/derivlab/bin \
 && for t in ${targets}; do install -s -m 0755 "/build/bin/$t" /opt/derivlab/bin/; done

# The runtime packages are the Debian packages that own the shared libraries the executables
# load (libddsc0debian, libprotobuf32, libspdlog1.10, libfmt9, libstdc++6 ...), found with ldd
# and dpkg -S, so the list cannot drift from what the code links.
RUN set -e; \
    ldd /opt/derivlab/bin/* | awk '/=> \//{print $3}' | sort -u > /tmp/libs; \
    : > /tmp/pkgs; \
    while read -r lib; do \
      real=$(readlink -f "$lib"); \
      pkg=$( (dpkg -S "$lib" || dpkg -S "$real" || dpkg -S "/usr$lib" || dpkg -S "/usr$real" \
              || dpkg -S "${real#/usr}") 2>/dev/null | head -n 1 | cut -d: -f1); \
      if [ -z "$pkg" ]; then echo "no Debian package owns $lib" >&2; exit 1; fi; \
      echo "$pkg" >> /tmp/pkgs; \
    done < /tmp/libs; \
    sort -u /tmp/pkgs > /opt/derivlab/runtime-packages.txt; \
    echo "runtime packages:" $(cat /opt/derivlab/runtime-packages.txt)

# ---- runtime stage ----------------------------------------------------------------------------
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive

# Packages the executables run but do not link: gnuplot-nox draws the monitor's PNG plots.
ARG DERIVLAB_RUNTIME_EXTRA="gnuplot-nox"
COPY --from=build /opt/derivlab/runtime-packages.txt /opt/derivlab/runtime-packages.txt
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      $(cat /opt/derivlab/runtime-packages.txt) ${DERIVLAB_RUNTIME_EXTRA} \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb

COPY --from=build /opt/derivlab/bin/ /usr/local/bin/
# Default configs and Cyclone DDS profiles; compose mounts the repository's deploy/ over them.
COPY deploy/ /etc/derivlab/

# Every executable finds all its libraries, and the image holds no compiler.
RUN set -e; \
    if ldd /usr/local/bin/derivlab* | grep 'not found'; then exit 1; fi; \
    for c in cc gcc g++ c++ clang cmake ld as; do \
      if command -v "$c" >/dev/null; then echo "compiler $c in the runtime image" >&2; exit 1; fi; \
    done; \
    groupadd --system --gid 10001 derivlab; \
    useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/derivlab --create-home \
      --shell /usr/sbin/nologin derivlab; \
    mkdir -p /var/lib/derivlab/reports; \
    chown derivlab:derivlab /var/lib/derivlab/reports

USER derivlab
WORKDIR /var/lib/derivlab
# Safe default: loopback only. docker-compose.yaml selects the lab network profile explicitly.
ENV CYCLONEDDS_URI=file:///etc/derivlab/cyclonedds/loopback.xml \
    DERIVLAB_DOMAIN=0 \
    DERIVLAB_OUT=/var/lib/derivlab/reports
CMD ["derivlab-plant", "--help"]
