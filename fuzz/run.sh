#!/usr/bin/env bash
# Runs one fuzz target for a given time: fuzz/run.sh TARGET SECONDS [extra libFuzzer flags]
#   targets: scene_toml, scene_json, scene_mitsuba, checkpoint, mesh_obj, mesh_ply, mesh_gltf, mesh_serialized,
#   gltf_nodes, ply_header (`cargo fuzz list` in fuzz/)
# Needs cargo-fuzz (`cargo install cargo-fuzz`). cargo fuzz passes nightly-only flags to rustc; on a stable
# toolchain RUSTC_BOOTSTRAP=1 lets it. The corpus grows in fuzz/corpus/TARGET (not committed); crashes land
# in fuzz/artifacts/TARGET: copy each into crates/reflet/tests/fuzz_regressions/ and fix it.
set -euo pipefail
cd "$(dirname "$0")"
target=${1:?usage: fuzz/run.sh TARGET SECONDS}
seconds=${2:?usage: fuzz/run.sh TARGET SECONDS}
shift 2
mkdir -p "corpus/$target"
# Seed the scene corpora with the example scenes and the bad-input corpus.
case $target in
  scene_toml) cp -n ../scenes/seed/*.toml ../tests/bad/*.toml "corpus/$target/" 2>/dev/null || true ;;
  scene_json) cp -n ../tests/bad/*.json "corpus/$target/" 2>/dev/null || true ;;
  # Small Mitsuba scenes covering the grammar (defaults, refs, transforms) and the common plugins.
  scene_mitsuba) printf '%s' '<scene version="3.0.0"><default name="spp" value="4"/><integrator type="path"><integer name="max_depth" value="4"/></integrator><sensor type="perspective"><float name="fov" value="45"/><transform name="to_world"><lookat origin="0,0,-4" target="0,0,0" up="0,1,0"/></transform><sampler type="independent"><integer name="sample_count" value="$spp"/></sampler><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="box"/></film></sensor><bsdf type="twosided" id="w"><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.5, 0.2"/></bsdf></bsdf><shape type="sphere"><ref id="w"/></shape><shape type="rectangle"><transform name="to_world"><scale value="3"/><translate z="2"/></transform><bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.1"/></bsdf></shape><shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform><emitter type="area"><spectrum name="radiance" value="400:1, 700:3"/></emitter></shape><emitter type="point"><point name="position" x="1" y="1" z="-2"/><rgb name="intensity" value="5"/></emitter></scene>' \
      > "corpus/$target/small.xml" ;;
  checkpoint)
    # A few valid checkpoints, made by reflet itself.
    if [ ! -e "corpus/$target/seed-4x3.ck" ]; then
      png=$(mktemp --suffix .png)
      while read -r w h spp; do
        cargo run -q --manifest-path ../Cargo.toml -p reflet-cli -- render --width "$w" --height "$h" --spp "$spp" \
          --checkpoint "corpus/$target/seed-${w}x$h.ck" -o "$png" --quiet
      done <<< $'4 3 8\n1 1 1\n7 2 40'
      rm -f "$png"
    fi ;;
  # Small valid meshes to start from (a tetrahedron in each format).
  mesh_obj) printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nvt 0 0\nf 1/1/1 2/1/1 3/1/1\nf 1 2 4\nf 1 3 4\nf 2 3 4\n' \
      > "corpus/$target/tetra.obj" ;;
  mesh_ply) printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n' \
      > "corpus/$target/tetra.ply" ;;
  mesh_gltf) printf '%s' '{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","max":[1,1,0],"min":[0,0,0]}],"bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]}' \
      > "corpus/$target/triangle.gltf" ;;
  # A node graph: 3 nodes (0 → 1 → 2, 2 holds the mesh), root 0.
  gltf_nodes) printf '\x02\x01\x01\x01\x02\x08\x01\x00' > "corpus/$target/chain" ;;
  # A tetrahedron's header and body (binary little-endian), split at 0xFF.
  ply_header) { printf 'format binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\xff'
      z='\0\0\0\0' one='\0\0\x80\x3f'
      printf "$z$z$z$one$z$z$z$one$z"'\x03\0\0\0\0\x01\0\0\0\x02\0\0\0'; } > "corpus/$target/triangle" ;;
  # A serialized triangle (version 3, zlib-compressed), written with Python's zlib.
  mesh_serialized) python3 -c 'import struct,zlib,sys; body=struct.pack("<IQQ",0x1000,3,1)+struct.pack("<9f",0,0,0,1,0,0,0,1,0)+struct.pack("<3I",0,1,2); sys.stdout.buffer.write(struct.pack("<HH",0x041C,3)+zlib.compress(body)+struct.pack("<II",0,1))' \
      > "corpus/$target/triangle.serialized" ;;
esac
# The mesh targets write each input to a file and import it: in memory (/dev/shm) that runs at about
# 20,000 executions a second, on disk at 1,000-5,000 (docs/reliability.md).
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then
  export TMPDIR=/dev/shm
fi
export RUSTC_BOOTSTRAP=1
exec cargo fuzz run --sanitizer none "$target" "corpus/$target" -- \
  -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 "$@"
