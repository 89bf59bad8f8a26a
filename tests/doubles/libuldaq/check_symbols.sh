#!/bin/sh
# Usage: check_symbols.sh PYTHON LIBRARY
# Diffs the ul* functions the installed uldaq wrapper calls (every `lib.ulXxx`
# in its sources: most are resolved at import, a few only when first called)
# against the ul* functions LIBRARY exports.  Any difference fails.
set -eu
python=$1
lib=$2
# find_spec locates the package without importing it (importing needs libuldaq).
pkg=$("$python" -c 'import importlib.util as u; print(u.find_spec("uldaq").submodule_search_locations[0])')
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
grep -ohE '\blib\.ul[A-Za-z0-9_]+' "$pkg"/*.py | sed 's/^lib\.//' | sort -u >"$tmp/wrapper"
nm -D --defined-only "$lib" | awk '$2 == "T" && $3 ~ /^ul/ { print $3 }' | sort -u >"$tmp/exported"
if ! diff -u "$tmp/wrapper" "$tmp/exported"; then
	echo "check_symbols: $lib does not export exactly the functions of $pkg (- missing, + extra)" >&2
	exit 1
fi
echo "check_symbols: $lib exports all $(wc -l <"$tmp/wrapper") ul* functions used by $pkg"
