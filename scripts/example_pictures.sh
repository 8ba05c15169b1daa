#!/usr/bin/env bash
# The before and after pictures of every example (examples/*/before.png and
# after.png), as its README shows them: each case morphed as its README says, then
# both meshes drawn by `meshmorph render` in one view, coloured by scaled Jacobian
# over 0..1 so the two compare at a glance. Volumes are cut (--clip) to show the
# interior that moved. Run after a change to the renderer or an example:
#   scripts/example_pictures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${MESHMORPH:-target/release/meshmorph}
if [ ! -x "$bin" ]; then
  cargo build --release -q -p meshmorph
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# case, mesh, morph flags, render flags
cases=(
  "hole2d|plate_with_hole.msh|--motion examples/hole2d/motion_12.toml|--edges"
  "sphere_shell|shell.msh|--motion examples/sphere_shell/motion.toml|--clip z=0 --view z --edges"
  "hole3d|block_with_cavity.msh|--motion examples/hole3d/motion.toml|--clip z=0.5 --view z --edges"
  "cylinder_slide|cylinder_with_hole.msh|--motion examples/cylinder_slide/motion.toml --kernel wendland-c2 --radius 1.5 --poly none|--clip z=0.5 --view z --edges"
  "tfi_channel|channel.vtk|--motion examples/tfi_channel/motion.toml --method tfi|--edges"
  "flapping_wings|wings.vtk|--motion examples/flapping_wings/motion.toml|--edges"
  "bent_wing|wing.vtk|--motion examples/bent_wing/motion.toml|--clip x=0 --view x --edges"
  "rotating_block|block2d.vtk|--motion examples/rotating_block/motion.toml|--edges"
)
for line in "${cases[@]}"; do
  IFS='|' read -r case mesh morph render <<<"$line"
  dir=examples/$case
  # shellcheck disable=SC2086
  "$bin" --quiet morph "$dir/$mesh" -o "$tmp/$case.vtu" $morph
  for stage in before after; do
    src="$dir/$mesh"
    [ "$stage" = after ] && src="$tmp/$case.vtu"
    # shellcheck disable=SC2086
    "$bin" --quiet render "$src" -o "$dir/$stage.png" --color quality:scaled_jacobian \
      --range 0:1 --size 480x360 --title "$case, $stage" $render
  done
  echo "$dir: before.png, after.png"
done
