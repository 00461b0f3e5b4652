#!/usr/bin/env bash
# Rebuilds the committed seed corpora fuzz/corpus/<target>/ (fuzz/README.md, "Corpora").
# Sources: the files the loader tests write (build/release/test-scratch/<Suite.Test>/<folder>/,
# after ctest --preset release -R "Gltf|Obj|Cameras|GiFile|GiAtlas|Exr|StrictInput|InputRules"),
# small GI cells from gloam_fuzz_gi_seeds (build/fuzz), a few bake manifests and small EXRs made
# with oiiotool. Nothing from ../shared is copied into the repo: fuzz/run.sh adds the real
# scenes' small files as extra, uncommitted seeds when ../shared is there.
# Multi-file inputs join their files with targets.h's kPartSeparator ("\n@@@\n"), the names
# they refer to rewritten to the fixed names the targets write (b.bin, m.mtl, t.png).
set -euo pipefail
cd "$(dirname "$0")/.."
SCRATCH=build/release/test-scratch
SEP=$'\n@@@\n'
[ -d "$SCRATCH" ] || { echo "no $SCRATCH: run the loader tests of the release build first" >&2; exit 1; }
[ -x build/fuzz/fuzz/gloam_fuzz_gi_seeds ] || { echo "build the fuzz preset first (./dev build fuzz)" >&2; exit 1; }
# The tests' folders by their own names (S/<folder>), whichever test wrote them.
S=$(mktemp -d)
trap 'rm -rf "$S"' EXIT
for d in "$SCRATCH"/*/*/; do ln -sfn "$PWD/$d" "$S/$(basename "$d")"; done

C=fuzz/corpus
rm -rf "$C"
mkdir -p "$C"/{gltf,obj,cameras,gi_cell,gi_file,gi_manifest,exr}

# ---- glTF / GLB: every scene file the tests write, as written.
for f in "$S"/gltf-*/*.glb "$S"/gltf-*/*.gltf "$S"/gltf-*/*.GLTF "$S"/gltf-err-file/* "$S"/rules-gltf-uris/scene/*.gltf \
         "$S"/rules-memory/*.gltf "$S"/rules-nesting/deep.gltf "$S"/strict-*/*.gltf; do
  [ -f "$f" ] || continue
  case "$f" in *.png|*.bin) continue ;; esac
  d=$(basename "$(dirname "$f")")
  cp "$f" "$C/gltf/$d-$(basename "$f")"
done
# With their external files, joined (URIs renamed to b.bin and t.png).
{ sed 's/"external.bin"/"b.bin"/' "$S/gltf-text/External.GLTF"; printf '%s' "$SEP"; cat "$S/gltf-text/external.bin"; } \
  >"$C/gltf/join-external-buffer.gltf"
{ sed 's#"tex/checker.png"#"t.png"#' "$S/gltf-texture/quad.gltf"; printf '%s' "$SEP"; printf '%s' "$SEP"; \
  cat "$S/gltf-texture/tex/checker.png"; } >"$C/gltf/join-texture.gltf"
{ sed 's#"garbage.png"#"t.png"#' "$S/gltf-err-texture/undecodable.gltf"; printf '%s' "$SEP"; printf '%s' "$SEP"; \
  cat "$S/gltf-err-texture/garbage.png"; } >"$C/gltf/join-undecodable-texture.gltf"

# ---- OBJ / MTL: single files, then OBJ + MTL (+ texture) joined (mtllib m.mtl, map_Kd t.png).
for f in "$S"/obj-*/*.obj "$S"/camjson-scene/*.obj "$S"/strict-obj/*.obj "$S"/strict-empty/*.obj \
         "$S"/rules-obj/scene/*.obj "$S"/rules-memory/*.obj; do
  [ -f "$f" ] || continue
  cp "$f" "$C/obj/$(basename "$(dirname "$f")")-$(basename "$f")"
done
join_obj() {  # OUT OBJ MTL [PNG]
  local out=$1 obj=$2 mtl=$3 png=${4:-}
  { sed 's/^mtllib .*/mtllib m.mtl/' "$obj"; printf '%s' "$SEP"; sed 's/^map_Kd .*/map_Kd t.png/' "$mtl"
    if [ -n "$png" ]; then printf '%s' "$SEP"; cat "$png"; fi; } >"$C/obj/$out"
}
join_obj join-cube.obj "$S/obj-cube/cube.obj" "$S/obj-cube/cube.mtl"
join_obj join-textured.obj "$S/obj-textured/quad.obj" "$S/obj-textured/mat/quad.mtl" "$S/obj-textured/mat/checker.png"
join_obj join-broken-texture.obj "$S/obj-err-missing/notex.obj" "$S/obj-err-missing/notex.mtl" \
  "$S/obj-err-missing/textures/broken.png"
join_obj join-bad-mtl.obj "$S/strict-obj/bad0.obj" "$S/strict-obj/bad.mtl"

# ---- cameras.json
for f in "$S"/camjson-*/cameras.json "$S"/gltf-camjson/cameras.json; do
  [ -f "$f" ] && cp "$f" "$C/cameras/$(basename "$(dirname "$f")").json"
done
cat >"$C/cameras/fields.json" <<'EOF'
{"cameras": [{"name": "a", "position": [0, 0, 0], "target": [0, 0, -1], "up": [0, 1, 0], "vfov_deg": 60,
  "znear": 0.01, "aspect": 1.5}],
 "sun": {"direction_to_sun": [1, 2, 3], "illuminance_lux_or_rgb": [1e5, 1e5, 1e5], "angular_diameter_deg": 0.53}}
EOF

# ---- GI cells: small valid ones (every component, K_tod 2 and 3, Gy 1 and 2), and a
# 10-byte file the atlas test writes.
build/fuzz/fuzz/gloam_fuzz_gi_seeds "$C/gi_cell"
[ -f "$S/gi_atlas/cell_1_0_0.gloamgi" ] && cp "$S/gi_atlas/cell_1_0_0.gloamgi" "$C/gi_cell/atlas-short.gloamgi"
cp "$C"/gi_cell/* "$C/gi_file/"

# ---- bake manifests: the one a test bake writes, and small ones by hand.
[ -f "$S/cli-bake-resume/cells/bake.manifest" ] && cp "$S/cli-bake-resume/cells/bake.manifest" "$C/gi_manifest/room.manifest"
printf 'gloam-gi-bake 1\nkey 0123456789abcdef\ncomplete 0\ncells 2\n-1 0 2\n0 0 0\n' >"$C/gi_manifest/two.manifest"
printf 'gloam-gi-bake 1\nkey ffffffffffffffff\ncomplete 1\ncells 0\n' >"$C/gi_manifest/empty.manifest"
printf 'gloam-gi-bake 2\nkey 0123456789abcdef\nscene fedcba9876543210\ncomplete 1\ncells 2\n-1 0 2\n0 0 0\n' >"$C/gi_manifest/v2.manifest"

# ---- EXR: the small files the EXR tests write, and one of each compression and layout.
for f in "$S"/exr_tiled/tiled.exr "$S"/exr_readonly/out.exr "$S"/exr_roundtrip/gbuffer.exr \
         "$S"/exr_read_errors/{garbage,header,magic}.exr; do
  [ -f "$f" ] && cp "$f" "$C/exr/$(basename "$(dirname "$f")")-$(basename "$f")"
done
O="oiiotool --nosoftwareattrib"
for comp in none rle zips zip piz pxr24 b44 b44a dwaa dwab; do
  $O --pattern checker 8x4 3 -d half --compression $comp -o "$C/exr/oiio-$comp.exr"
done
$O --pattern checker 4x4 2 -d float --compression zip --origin +3+5 -o "$C/exr/oiio-origin-float.exr"
$O --pattern checker 4x4 1 -d uint32 --chnames materialId --compression none -o "$C/exr/oiio-uint.exr"
$O --pattern checker 8x8 4 -d half --tile 4 4 --compression zip -o "$C/exr/oiio-tiled.exr"
$O --pattern checker 8x8 1 -d half -otex:fileformatname=openexr "$C/exr/oiio-mipmap.exr"
$O --pattern checker 4x4 1 -d half --pattern checker 4x4 1 -d half --siappend -o "$C/exr/oiio-multipart.exr"

# The tests write absolute paths of this machine into some files: a generic one instead.
grep -rl "$PWD" "$C" | while read -r f; do sed -i "s#$PWD/[^\"[:space:]]*/\([^/\"[:space:]]*\)#/etc/gloam/\1#g" "$f"; done

chmod -R u+w "$C"
for t in "$C"/*; do
  echo "$(basename "$t"): $(find "$t" -type f | wc -l) files, $(cat "$t"/* | wc -c) bytes"
done
echo "total: $(cat "$C"/*/* | wc -c) bytes"
