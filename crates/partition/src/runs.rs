//! Cells copied one by one into blocks: a block per run of cells of one type, so
//! that cells keep the order they are given in (and with it their cell data).

use meshmorph_core::{CellBlock, CellBlockBuilder, MeshError};

/// Cells gathered into blocks, a new block whenever the type changes or the caller
/// asks for one.
#[derive(Debug)]
pub struct Runs {
    blocks: Vec<CellBlock>,
    open: Option<CellBlockBuilder>,
    /// Whether every cell pushed came with an id.
    all_ids: bool,
    count: usize,
}

impl Runs {
    pub fn new() -> Runs {
        Runs {
            blocks: Vec::new(),
            open: None,
            all_ids: true,
            count: 0,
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
        if self.open.as_ref().is_some_and(|r| r.cell_type() != t) {
            self.cut()?;
        }
        let run = self.open.get_or_insert_with(|| CellBlockBuilder::new(t));
        run.push_cell_of(block, i, map);
        match block.ids() {
            Some(ids) => run.push_id(ids[i]),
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
