#!/usr/bin/env bash
# Make sure Dr.Jit's LLVM backend has a usable libLLVM (>= 16).
#
# drjit 1.5 aborts the whole process with LLVM 14 or 15 ("LLVM ERROR: Cannot
# select ... fminimum"). On Debian/Ubuntu as root this installs libllvm19; as
# another user it prints the command to run. Without a usable LLVM, imageform
# falls back to the scalar variants (variant detection probes in a subprocess).
set -u
newest=0
while read -r major; do
  [ -n "$major" ] && [ "$major" -gt "$newest" ] && newest=$major
done < <( { ldconfig -p 2>/dev/null | grep -oE 'libLLVM(-|\.so\.)[0-9]+' ;
            ls /usr/lib/*/libLLVM* /usr/lib/llvm-*/lib/libLLVM* 2>/dev/null | grep -oE 'libLLVM(-|\.so\.)[0-9]+' ; } \
          | grep -oE '[0-9]+$' | sort -u)
if [ "$newest" -ge 16 ]; then
  echo "ensure-llvm: libLLVM $newest found (>= 16): the LLVM variants can run."
  exit 0
fi
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "ensure-llvm: newest libLLVM is ${newest} (< 16); installing Debian's libllvm19 ..."
  if [ -z "$(ls -A /var/lib/apt/lists 2>/dev/null | grep -v -e lock -e partial)" ]; then
    apt-get update -qq || true
  fi
  if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libllvm19 >/dev/null 2>&1; then
    apt-get update -qq || true
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libllvm19 >/dev/null 2>&1 || {
      echo "ensure-llvm: WARNING: could not install libllvm19; imageform will fall back to the scalar variants." >&2
      exit 0
    }
  fi
  echo "ensure-llvm: libllvm19 installed."
  exit 0
fi
echo "ensure-llvm: WARNING: newest libLLVM is ${newest} (< 16), so drjit's LLVM backend would abort." >&2
echo "ensure-llvm: run as root:  apt-get update && apt-get install -y libllvm19" >&2
echo "ensure-llvm: until then imageform uses the scalar variants (slower)." >&2
exit 0
