#!/usr/bin/env bash
# Installs those of the given Debian packages that are missing (apt-get as root, or with sudo);
# nothing when all are installed. The one place scripts/setup.sh and scripts/fuzz.sh install from.
#   scripts/install_packages.sh WHO PACKAGE...   WHO names the caller in the message
set -euo pipefail
who="$1"
shift
missing=()
for package in "$@"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "$who: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
