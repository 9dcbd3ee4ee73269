#!/usr/bin/env bash
# Renders every scene of scenes/ (the seed's figures too) with two builds of reflet and compares the
# files byte for byte: the PNG, a linear EXR (every f32 of the image, not only its 8-bit rounding) and the
# three AOVs. A refactoring that keeps each operation and its order must leave them all identical.
#
#   bash bench/compare_images.sh OLD NEW [--spp N] [--threads N] [--keep DIR]
#
# OLD and NEW are reflet binaries or git revisions (built with `cargo build --release` in a temporary
# worktree under target/compare/, once per revision). --spp overrides every scene's sample count (a
# quicker check; the default renders each scene as written). The sky scene's map is made first with
# OLD's `reflet sky`, the bunnies need ../shared/data/Bunny.obj. Exit status 1 if any file differs.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

usage() { sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[[ $# -ge 2 ]] || usage
old="$1" new="$2"
shift 2
extra=() keep=""
while [[ $# -gt 0 ]]; do
    case "$1" in
        --spp|--threads) extra+=("$1" "$2"); shift 2 ;;
        --keep) keep="$2"; shift 2 ;;
        *) usage ;;
    esac
done

# A binary for OLD or NEW: the path itself, or the release build of that revision.
binary() {
    if [[ -x "$1" && -f "$1" ]]; then
        realpath "$1"
        return
    fi
    local rev dir
    rev="$(git rev-parse --verify "$1^{commit}")"
    dir="$root/target/compare/$rev"
    if [[ ! -x "$dir/bin/reflet" ]]; then
        rm -rf "$dir/src"
        git worktree add --detach "$dir/src" "$rev" >&2
        (cd "$dir/src" && CARGO_TARGET_DIR="$dir/target" cargo build --release --locked -p reflet-cli >&2)
        mkdir -p "$dir/bin"
        cp "$dir/target/release/reflet" "$dir/bin/reflet"
        git worktree remove --force "$dir/src"
    fi
    echo "$dir/bin/reflet"
}
old_bin="$(binary "$old")"
new_bin="$(binary "$new")"

out="${keep:-$(mktemp -d)}"
mkdir -p "$out/old" "$out/new"
[[ -n "$keep" ]] || trap 'rm -rf "$out"' EXIT
[[ -f scenes/sky.exr ]] || "$old_bin" sky --out scenes/sky.exr >/dev/null

differ=0 compared=0
for scene in scenes/*.toml scenes/seed/*.toml; do
    name="$(basename "$scene" .toml)"
    for side in old new; do
        bin="$old_bin"
        [[ "$side" == new ]] && bin="$new_bin"
        start=$(date +%s.%N)
        # --allow-outside: the bunnies read ../shared/data, outside scenes/ (the repository's own scenes).
        "$bin" render "$scene" -o "$out/$side/$name.png" --quiet --allow-outside "${extra[@]}"
        "$bin" render "$scene" -o "$out/$side/$name.exr" --quiet --allow-outside --aov albedo,normal,depth "${extra[@]}"
        printf '%-34s %s %6.2f s\n' "$name" "$side" "$(echo "$(date +%s.%N) - $start" | bc)"
    done
    for f in "$out/old/$name".*; do
        g="$out/new/$(basename "$f")"
        compared=$((compared + 1))
        if ! cmp -s "$f" "$g"; then
            echo "DIFFERS: $(basename "$f")"
            differ=$((differ + 1))
        fi
    done
done
echo "$compared files compared, $differ differ (old $old_bin, new $new_bin${extra[*]:+, ${extra[*]}})"
[[ $differ -eq 0 ]]
