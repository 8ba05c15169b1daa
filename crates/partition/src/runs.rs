//! Cells copied one by one into blocks: a block per run of cells of one type, so
//! that cells keep the order they are given in (and with it their cell data).

use meshmorph_core::{CellBlock, CellType, MeshError, PolyhedronFaces};

/// Cells gathered into blocks, a new block whenever the type changes or the caller
/// asks for one.
#[derive(Debug, Default)]
pub struct Runs {
    blocks: Vec<CellBlock>,
    open: Option<Run>,
    /// Whether every cell pushed came with an id.
    all_ids: bool,
    count: usize,
}

#[derive(Debug)]
struct Run {
    cell_type: CellType,
    connectivity: Vec<usize>,
    offsets: Vec<usize>,
    faces: PolyhedronFaces,
    ids: Vec<u64>,
}

impl Runs {
    pub fn new() -> Runs {
        Runs {
            all_ids: true,
            ..Runs::default()
        }
    }

    /// Close the open block, so that the next cell starts another.
    pub fn cut(&mut self) -> Result<(), MeshError> {
        if let Some(run) = self.open.take() {
            self.blocks.push(run.into_block(self.all_ids)?);
        }
        Ok(())
    }

    /// Cell `i` of `block`, its points renumbered by `map`.
    pub fn push(
        &mut self,
        block: &CellBlock,
        i: usize,
        map: impl Fn(usize) -> usize,
    ) -> Result<(), MeshError> {
        let t = block.cell_type();
        if self.open.as_ref().is_some_and(|r| r.cell_type != t) {
            self.cut()?;
        }
        let run = self.open.get_or_insert_with(|| Run::new(t));
        match (t, block.faces()) {
            (CellType::Polyhedron, Some(faces)) => {
                for face in faces.cell_faces(i) {
                    run.faces
                        .face_connectivity
                        .extend(face.iter().map(|&p| map(p)));
                    run.faces
                        .face_offsets
                        .push(run.faces.face_connectivity.len());
                }
                run.faces
                    .cell_face_offsets
                    .push(run.faces.face_offsets.len() - 1);
            }
            _ => {
                run.connectivity
                    .extend(block.cell(i).iter().map(|&p| map(p)));
                run.offsets.push(run.connectivity.len());
            }
        }
        match block.ids() {
            Some(ids) => run.ids.push(ids[i]),
            None => self.all_ids = false,
        }
        self.count += 1;
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.count
    }

    /// The blocks, with their cells' ids when every cell had one.
    pub fn into_blocks(mut self) -> Result<Vec<CellBlock>, MeshError> {
        self.cut()?;
        let mut blocks = self.blocks;
        if !self.all_ids {
            for b in &mut blocks {
                b.clear_ids();
            }
        }
        Ok(blocks)
    }
}

impl Run {
    fn new(cell_type: CellType) -> Run {
        Run {
            cell_type,
            connectivity: Vec::new(),
            offsets: vec![0],
            faces: PolyhedronFaces {
                face_connectivity: Vec::new(),
                face_offsets: vec![0],
                cell_face_offsets: vec![0],
            },
            ids: Vec::new(),
        }
    }

    fn into_block(self, with_ids: bool) -> Result<CellBlock, MeshError> {
        let block = match self.cell_type {
            CellType::Polygon => CellBlock::polygons(self.connectivity, self.offsets)?,
            CellType::Polyhedron => CellBlock::polyhedra(self.faces)?,
            t => CellBlock::new(t, self.connectivity)?,
        };
        if with_ids {
            block.with_ids(self.ids)
        } else {
            Ok(block)
        }
    }
}
