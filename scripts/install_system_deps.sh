#!/usr/bin/env bash
# Installs the Debian packages nbrdf-explorer needs, only when some are missing.
#   libegl1 libgl1 libgl1-mesa-dri : headless moderngl through EGL (Mesa llvmpipe on CPU)
#   libllvm19                      : Mitsuba 3's llvm_ad_rgb variant (system LLVM 14/15 crash it)
#   chromium libatomic1            : browser tests        } only with --dev
#   docker-compose                 : compose-file check   }
# Usage: scripts/install_system_deps.sh [--dev]
# Runs apt-get as root, or through sudo; does nothing when everything is present.
set -euo pipefail
pkgs=(libegl1 libgl1 libgl1-mesa-dri libllvm19)
if [ "${1:-}" = "--dev" ]; then pkgs+=(chromium libatomic1 docker-compose); fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install_system_deps: missing Debian packages ${missing[*]} and no apt-get here; install them by hand" >&2
  exit 1
fi
if [ "$(id -u)" -eq 0 ]; then sudo=(); elif command -v sudo >/dev/null 2>&1; then sudo=(sudo); else
  echo "install_system_deps: need root or sudo to install ${missing[*]}" >&2
  exit 1
fi
echo "install_system_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
