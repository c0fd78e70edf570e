#!/usr/bin/env bash
# Installs everything Whiteout needs on a Debian 12 machine, as root. Idempotent: a second run
# only checks what is already there.
#
# shaderc: Debian's libshaderc.so is under-linked and unusable (shared/notes/toolchain.md), and
# shaderc-sys's own source build costs ~12 minutes per profile. We instead compile Debian's *own*
# shaderc 2023.2 sources against Debian's static glslang/SPIRV-Tools and merge them into
# libshaderc_combined.a (~10 s). .cargo/config.toml points shaderc-sys at that file through a
# `links` override, so a missing library fails the link loudly instead of falling back silently.
set -euo pipefail

CACHE="${WHITEOUT_CACHE:-/root/.cache/whiteout}"
SHADERC_LIB="$CACHE/shaderc/lib/libshaderc_combined.a"
PKGS=(mesa-vulkan-drivers libvulkan1 libvulkan-dev vulkan-tools vulkan-validationlayers
      glslang-tools glslang-dev spirv-tools xvfb graphviz g++ dpkg-dev imagemagick
      renderdoc gfxreconstruct pkg-config spirv-headers cmake python3
      assimp-testmodels assimp-utils blender-data fonts-dejavu-core xdotool openbox)

log() { echo "[setup] $*" >&2; }

install_packages() {
  local missing=()
  for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ "${#missing[@]}" -gt 0 ]; then
    log "installing: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
  fi
}

# A deb-src list derived from the machine's own apt configuration (deb822 or one-line format),
# passed to apt-get with -o so /etc/apt stays untouched.
write_src_list() {
  local dir="$1"
  mkdir -p "$dir/sources.list.d"
  : > "$dir/sources.list"
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -e "$f" ] && sed -e 's/^Types: *deb$/Types: deb-src/' "$f" > "$dir/sources.list.d/$(basename "$f")"
  done
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] && sed -n -e 's/^deb /deb-src /p' "$f" >> "$dir/sources.list"
  done
  return 0
}

build_shaderc() {
  if [ -f "$SHADERC_LIB" ]; then log "shaderc: $SHADERC_LIB present"; return; fi
  local work="$CACHE/shaderc/build"
  rm -rf "$work"; mkdir -p "$work" "$(dirname "$SHADERC_LIB")"
  write_src_list "$work/apt"
  local aptopts=(-o "Dir::Etc::SourceList=$work/apt/sources.list"
                 -o "Dir::Etc::SourceParts=$work/apt/sources.list.d"
                 -o "Dir::State::Lists=$work/apt/lists" -o "Dir::Cache=$work/apt/cache")
  mkdir -p "$work/apt/lists/partial" "$work/apt/cache/archives/partial"
  log "shaderc: fetching Debian's shaderc source"
  apt-get "${aptopts[@]}" update -qq
  (cd "$work" && apt-get "${aptopts[@]}" source --download-only shaderc >&2)
  (cd "$work" && dpkg-source -x --no-check shaderc_*.dsc src >&2)
  log "shaderc: compiling"
  local objs=()
  for cc in "$work"/src/libshaderc/src/shaderc.cc $(ls "$work"/src/libshaderc_util/src/*.cc | grep -v _test.cc); do
    local o="$work/$(basename "$cc" .cc).o"
    g++ -O2 -fPIC -std=c++17 -DENABLE_HLSL -I/usr/include/glslang \
        -I"$work/src/libshaderc/include" -I"$work/src/libshaderc_util/include" -c "$cc" -o "$o"
    objs+=("$o")
  done
  ar rcs "$work/libshaderc_own.a" "${objs[@]}"
  local mri="$work/combine.mri"
  { echo "CREATE $SHADERC_LIB.tmp"; echo "ADDLIB $work/libshaderc_own.a"
    for l in glslang MachineIndependent GenericCodeGen OSDependent OGLCompiler SPIRV SPIRV-Tools-opt SPIRV-Tools; do
      echo "ADDLIB /usr/lib/x86_64-linux-gnu/lib$l.a"; done
    echo SAVE; echo END; } > "$mri"
  ar -M < "$mri"
  mv "$SHADERC_LIB.tmp" "$SHADERC_LIB"
  log "shaderc: built $SHADERC_LIB"
}

# The lighting scene's skinned character: Debian's assimp-testmodels ships it as a DirectX .X
# file, which assimp-utils converts to glTF (toolchain notes).
make_assets() {
  local out="$CACHE/assets/epileptic.glb"
  [ -f "$out" ] && return
  mkdir -p "$(dirname "$out")"
  assimp export /usr/share/assimp/models/X/BCN_Epileptic.X "$out.tmp.glb" -fglb2 >&2
  mv "$out.tmp.glb" "$out"
  log "assets: made $out"
}

install_packages
build_shaderc
make_assets
