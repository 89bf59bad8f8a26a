#!/usr/bin/env bash
# Build and install MCC's libuldaq on the lab PC (SPEC §10; hal/README.md), as MCC
# documents it: the release tarball, libusb-1.0-0-dev, ./configure && make && make install,
# then ldconfig. Run as root: sudo scripts/install-libuldaq.sh [--force]
#
# Idempotent: when this version was installed by this script (or any libuldaq is in the
# linker cache) it only refreshes the cache; --force rebuilds. Never run it in CI: the tests
# use the fake library of tests/doubles/libuldaq.
#
# Environment: LIBULDAQ_VERSION (default 1.2.1); LIBULDAQ_SHA256 (optional: the tarball's
# expected SHA-256, checked before anything is built).
set -euo pipefail

VERSION="${LIBULDAQ_VERSION:-1.2.1}"
TARBALL="libuldaq-${VERSION}.tar.bz2"
URL="https://github.com/mccdaq/uldaq/releases/download/v${VERSION}/${TARBALL}"
PREFIX=/usr/local
STAMP="${PREFIX}/share/libuldaq/installed-by-prctl"

say() { printf 'install-libuldaq: %s\n' "$*"; }
die() { printf 'install-libuldaq: %s\n' "$*" >&2; exit 1; }

force=0
for arg in "$@"; do
    case "$arg" in
        --force) force=1 ;;
        -h | --help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
        *) die "unknown argument '$arg'; usage: sudo $0 [--force]" ;;
    esac
done

[[ ${EUID} -eq 0 ]] || die "must run as root (it installs packages and into ${PREFIX}): sudo $0"

if [[ ${force} -eq 0 ]]; then
    if [[ -f ${STAMP} && "$(cat "${STAMP}")" == "${VERSION}" ]]; then
        ldconfig
        say "libuldaq ${VERSION} is installed already; --force rebuilds it"
        exit 0
    fi
    if ldconfig -p | grep -q 'libuldaq\.so\.1 '; then
        say "a libuldaq is installed already ($(ldconfig -p | grep 'libuldaq\.so\.1 ' | head -n 1 | sed 's/.*=> //')); --force replaces it with ${VERSION}"
        exit 0
    fi
fi

if command -v apt-get > /dev/null; then
    say "installing the build dependencies (libusb-1.0-0-dev, a C++ compiler, make)"
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        ca-certificates curl bzip2 g++ make libusb-1.0-0-dev
else
    say "no apt-get: make sure libusb-1.0 (development files), g++, make, curl and bzip2 are installed"
fi

work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
cd "${work}"

say "downloading ${URL}"
curl -fL --retry 3 -o "${TARBALL}" "${URL}"
if [[ -n ${LIBULDAQ_SHA256:-} ]]; then
    echo "${LIBULDAQ_SHA256}  ${TARBALL}" | sha256sum --check --quiet - \
        || die "${TARBALL} does not have the SHA-256 given in LIBULDAQ_SHA256"
fi
tar -xjf "${TARBALL}"
cd "libuldaq-${VERSION}"

say "building (./configure && make)"
./configure --prefix="${PREFIX}"
make -j "$(nproc)"
say "installing (make install; it adds MCC's udev rules for vendor 0x09db)"
make install
ldconfig

mkdir -p "$(dirname "${STAMP}")"
echo "${VERSION}" > "${STAMP}"
ldconfig -p | grep -q 'libuldaq\.so\.1 ' || die "libuldaq.so.1 is not in the linker cache after ldconfig"
say "libuldaq ${VERSION} installed in ${PREFIX}; next: the udev rule and group of hal/README.md"
