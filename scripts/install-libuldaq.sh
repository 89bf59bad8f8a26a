#!/usr/bin/env bash
# Build and install MCC's libuldaq on the lab PC (docs/design.md §10; hal/README.md), as MCC
# documents it: the release tarball, libusb-1.0-0-dev, ./configure && make && make install,
# then ldconfig. Run as root: sudo scripts/install-libuldaq.sh [--force] [TARBALL]
#
# TARBALL (or LIBULDAQ_TARBALL) is MCC's release tarball already on disk, for a lab PC
# without internet: nothing is downloaded then. Without it the tarball is downloaded from
# github.com/mccdaq/uldaq/releases; offline, that fails with one line saying so. The build
# dependencies are installed with apt-get only when one is missing.
#
# Idempotent: when this version was installed by this script (or any libuldaq is in the
# linker cache) it only refreshes the cache; --force rebuilds. Never run it in CI: the tests
# use the fake library of tests/doubles/libuldaq.
#
# Environment: LIBULDAQ_VERSION (default 1.2.1); LIBULDAQ_SHA256 (optional: the tarball's
# expected SHA-256, checked before anything is built); LIBULDAQ_TARBALL (as TARBALL).
set -euo pipefail

VERSION="${LIBULDAQ_VERSION:-1.2.1}"
TARBALL="libuldaq-${VERSION}.tar.bz2"
URL="https://github.com/mccdaq/uldaq/releases/download/v${VERSION}/${TARBALL}"
PREFIX=/usr/local
STAMP="${PREFIX}/share/libuldaq/installed-by-prctl"

say() { printf 'install-libuldaq: %s\n' "$*"; }
die() { printf 'install-libuldaq: %s\n' "$*" >&2; exit 1; }

force=0
local_tarball="${LIBULDAQ_TARBALL:-}"
for arg in "$@"; do
    case "$arg" in
        --force) force=1 ;;
        -h | --help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
        -*) die "unknown argument '$arg'; usage: sudo $0 [--force] [TARBALL]" ;;
        *) local_tarball="$arg" ;;
    esac
done
# checked before anything else, so a mistyped path is one line and nothing is touched
if [[ -n ${local_tarball} ]]; then
    [[ -f ${local_tarball} && -r ${local_tarball} ]] \
        || die "no readable tarball at '${local_tarball}'; give the path of ${TARBALL} from ${URL}"
    local_tarball="$(realpath "${local_tarball}")"
fi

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

tools=(g++ make bzip2)
[[ -n ${local_tarball} ]] || tools+=(curl)
has_deps() {
    local tool
    for tool in "${tools[@]}"; do command -v "${tool}" > /dev/null || return 1; done
    [[ -f /usr/include/libusb-1.0/libusb.h ]]
}
if has_deps; then
    say "the build dependencies (${tools[*]}, libusb-1.0 headers) are installed"
elif command -v apt-get > /dev/null; then
    say "installing the build dependencies (libusb-1.0-0-dev, a C++ compiler, make)"
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        --no-install-recommends ca-certificates curl bzip2 g++ make libusb-1.0-0-dev; } \
        > "${TMPDIR:-/tmp}/install-libuldaq-apt.log" 2>&1 \
        || die "apt-get could not install the build dependencies (offline?; log in ${TMPDIR:-/tmp}/install-libuldaq-apt.log): install g++, make, bzip2 and libusb-1.0-0-dev, then run this again"
else
    die "no apt-get: install libusb-1.0 (development files) and ${tools[*]}, then run this again"
fi

work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
cd "${work}"

if [[ -n ${local_tarball} ]]; then
    say "using ${local_tarball} (nothing is downloaded)"
    cp "${local_tarball}" "${TARBALL}"
else
    say "downloading ${URL}"
    curl -fsL --retry 3 --connect-timeout 20 -o "${TARBALL}" "${URL}" \
        || die "cannot download ${URL} (offline?): fetch ${TARBALL} elsewhere and run sudo $0 PATH/TO/${TARBALL}"
fi
if [[ -n ${LIBULDAQ_SHA256:-} ]]; then
    echo "${LIBULDAQ_SHA256}  ${TARBALL}" | sha256sum --check --quiet - \
        || die "${TARBALL} does not have the SHA-256 given in LIBULDAQ_SHA256"
fi
tar -xjf "${TARBALL}" || die "${TARBALL} is not a bzip2 tar archive"
[[ -d libuldaq-${VERSION} ]] \
    || die "${TARBALL} holds no libuldaq-${VERSION}/; set LIBULDAQ_VERSION to the tarball's version"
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
