//! A morph shared among processes that each hold only their piece of the mesh (an
//! MPI run whose ranks read their own pieces of a `.pvtu`, or cut theirs from a
//! mesh each reads whole; see [`meshmorph_morph::pieces`]): the piece's morph with
//! the checks the whole mesh's morph gets, judged on the whole (its size, every
//! piece's problems), and the write options that make a piece's file one of the
//! whole's pieces. The processes' exchanges are the caller's [`Collective`].

use meshmorph_core::{FormatOptions, Mesh};
use meshmorph_morph::pieces::{Piece, PieceMotion};
use meshmorph_morph::shared::{Among, Collective};
use meshmorph_morph::{Choice, Progress};

use crate::{ApiError, Morphed};

/// This process's piece `mesh` morphed by `held` (the whole mesh's motion over the
/// piece's points and every source, [`crate::LoadedSpec::resolve_piece`]); every
/// process calls it together. The result's checks are the whole mesh's: its size
/// from every piece's bounds, and a problem on any piece is every piece's (the
/// other processes say another found it). `max_displacement` is the whole mesh's.
pub fn morph_piece(
    mesh: &Mesh,
    held: &PieceMotion,
    choice: &Choice,
    progress: &(dyn Fn(Progress) + Sync),
    collective: &dyn Collective,
) -> Result<Morphed, ApiError> {
    let share = Among::Piece(Piece {
        global: &held.global,
        collective,
    });
    let original = &held.points;
    let result = meshmorph_morph::choose::morph_mesh_among(
        mesh,
        original,
        choice,
        &held.motion,
        None,
        progress,
        Some(share),
    );
    let (points, report, solve) = meshmorph_morph::pieces::agree(collective, result)?;
    let own = mesh.points().len();
    let size = meshmorph_morph::pieces::bounds(collective, &original[..own])
        .map_or(1.0, |[low, high]| {
            meshmorph_morph::checks::diagonal(&[low, high])
        });
    let problems =
        meshmorph_morph::checks::check_result_sized(original, &points, &held.motion, size);
    let mut any = [!problems.is_empty()];
    collective.any(&mut any);
    if any[0] {
        return Err(ApiError::Unsound {
            problems: if problems.is_empty() {
                vec!["another process sharing the morph found its piece's result unsound".into()]
            } else {
                problems.iter().map(ToString::to_string).collect()
            },
        });
    }
    let final_source_error =
        meshmorph_morph::checks::final_source_error(original, &points, &held.motion);
    let mut moved = mesh.clone();
    let mut points = points;
    points.truncate(own);
    let (displacement, local_max) = crate::displacement_field(&points, mesh.points());
    let max_displacement = meshmorph_morph::pieces::max(collective, local_max);
    moved.set_points(points)?;
    moved.set_point_field(meshmorph_core::Field::f64("displacement", 3, displacement))?;
    Ok(Morphed {
        mesh: moved,
        report,
        max_displacement,
        final_source_error,
        solve,
    })
}

/// Set `options` so that `mesh`, the `rank`-th of `ranks` pieces of a mesh, is
/// written as that piece of the whole (`part`), its sets laid out as the whole
/// mesh's are (`set_layers`, from every piece's overlaps: each piece alone would
/// lay out only its own; left to each piece when the pieces' sets differ). Every
/// process calls it together.
pub fn part_write_options(
    mesh: &Mesh,
    rank: usize,
    ranks: usize,
    collective: &dyn Collective,
    options: &mut FormatOptions,
) {
    use meshmorph_core::disjoint::{layering, overlaps};
    use std::hash::{Hash, Hasher};
    options.set(meshmorph_core::PART_OPTION, format!("{rank}/{ranks}"));
    // The pieces' sets must be the same sets (their names) for one layout.
    let mut names = std::collections::hash_map::DefaultHasher::new();
    mesh.point_sets()
        .keys()
        .collect::<Vec<_>>()
        .hash(&mut names);
    mesh.cell_sets().keys().collect::<Vec<_>>().hash(&mut names);
    let mine = names.finish().to_le_bytes();
    if collective
        .all_gather(&mine)
        .iter()
        .any(|n| n[..] != mine[..])
    {
        return;
    }
    let mut points = overlaps(mesh.point_sets(), mesh.points().len());
    let mut cells = overlaps(mesh.cell_sets(), mesh.cell_count());
    let split = points.len();
    let mut both = std::mem::take(&mut points);
    both.append(&mut cells);
    collective.any(&mut both);
    let cells = both.split_off(split);
    let list = |layers: Vec<usize>| {
        layers
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join(".")
    };
    options.set(
        "set_layers",
        format!(
            "{};{}",
            list(layering(&both, mesh.point_sets().len())),
            list(layering(&cells, mesh.cell_sets().len()))
        ),
    );
}

/// The `rank`-th of `ranks` pieces of `whole`, cut along the Hilbert curve as a
/// write of `ranks` pieces cuts it ([`meshmorph_partition::assign`]), with each
/// point's and cell's place in `whole` as its global id: the part of a process
/// whose format holds no pieces (a single `.vtu`, a Gmsh file), or fewer than the
/// processes.
///
/// A run of the file's own point numbers would be cheaper to choose but not a
/// region: a mesher numbers its boundary's nodes before the volume's, so such a
/// range can hold a strip of every wall and share most of its points with the
/// others; the curve's pieces are compact, their cuts small.
pub fn cut_part(whole: &Mesh, rank: usize, ranks: usize) -> Result<Mesh, ApiError> {
    let mut shares = meshmorph_partition::assign(whole, ranks)?;
    if rank >= shares.len() {
        return Err(meshmorph_partition::PartitionError::Pieces {
            pieces: rank + 1,
            items: shares.len(),
        }
        .into());
    }
    Ok(meshmorph_partition::extract(
        whole,
        &shares.swap_remove(rank),
    )?)
}

/// Where each point of `part` (a part read with its global ids, as
/// [`meshmorph_core::PART_OPTION`] reads one) is in the whole mesh.
pub fn global_point_ids(part: &Mesh) -> Result<Vec<u64>, ApiError> {
    let field = part
        .point_field(meshmorph_core::names::GLOBAL_POINT_IDS)
        .filter(|f| f.components == 1)
        .ok_or_else(|| {
            meshmorph_morph::MorphError::input(format!(
                "the part has no {} to place its points in the whole mesh",
                meshmorph_core::names::GLOBAL_POINT_IDS
            ))
        })?;
    Ok((0..part.points().len())
        .map(|i| field.values.get_f64(i) as u64)
        .collect())
}
