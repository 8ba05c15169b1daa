//! The CGNS node tree as HDF5 holds it (the CGNS "SIDS-to-HDF5" mapping): every
//! node is an HDF5 group with the attributes `name` and `label` (33-byte
//! strings), `type` (3 bytes: `MT`, `I4`, `I8`, `R4`, `R8`, `C1`, `LK`) and
//! `flags`, and its data, when it has any, in the dataset ` data` (dimensions in
//! the reverse of CGNS's Fortran order).

use hdf5::types::FixedAscii;
use meshmorph_core::FormatError;

/// One node: its HDF5 group, name and label.
pub struct Node {
    pub group: hdf5::Group,
    pub name: String,
    pub label: String,
    pub kind: String,
}

pub fn h5(e: hdf5::Error) -> FormatError {
    FormatError::Unsupported(format!("HDF5: {e}"))
}

fn text(group: &hdf5::Group, attr: &str) -> Result<String, FormatError> {
    let a = group.attr(attr).map_err(h5)?;
    let bytes: Vec<u8> = match a.read_scalar::<FixedAscii<33>>() {
        Ok(s) => s.as_bytes().to_vec(),
        Err(_) => a
            .read_scalar::<FixedAscii<3>>()
            .map_err(h5)?
            .as_bytes()
            .to_vec(),
    };
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    Ok(String::from_utf8_lossy(&bytes[..end]).trim().to_string())
}

impl Node {
    pub fn open(group: hdf5::Group) -> Result<Node, FormatError> {
        Ok(Node {
            name: text(&group, "name")?,
            label: text(&group, "label")?,
            kind: text(&group, "type").unwrap_or_default(),
            group,
        })
    }

    /// The child nodes, in creation order when the file tracks it, else by name.
    pub fn children(&self) -> Result<Vec<Node>, FormatError> {
        let mut out = Vec::new();
        for name in self.group.member_names().map_err(h5)? {
            if name.starts_with(' ') {
                continue;
            }
            if let Ok(g) = self.group.group(&name) {
                out.push(Node::open(g)?);
            }
        }
        Ok(out)
    }

    pub fn child(&self, name: &str) -> Result<Option<Node>, FormatError> {
        Ok(self.children()?.into_iter().find(|c| c.name == name))
    }

    pub fn by_label(&self, label: &str) -> Result<Vec<Node>, FormatError> {
        Ok(self
            .children()?
            .into_iter()
            .filter(|c| c.label == label)
            .collect())
    }

    fn data(&self) -> Result<hdf5::Dataset, FormatError> {
        if self.kind == "LK" {
            return Err(FormatError::Unsupported(format!(
                "node {:?} is a link to another file: links are not read",
                self.name
            )));
        }
        self.group.dataset(" data").map_err(|_| {
            FormatError::Unsupported(format!(
                "node {:?} ({}) holds no data",
                self.name, self.label
            ))
        })
    }

    /// The node's dataset, once its size is one the file can hold: a dataset's
    /// shape is a size read from the file, and a chunked dataset with no chunks
    /// written (or a compressed one) can claim far more than the file's bytes.
    /// zlib expands at most 1032-fold, so a larger claim is an error, not an
    /// allocation.
    fn sized_data(&self, element_bytes: u64) -> Result<hdf5::Dataset, FormatError> {
        let data = self.data()?;
        let claimed = (data.size() as u64).saturating_mul(element_bytes);
        let stored = data.storage_size();
        if claimed > stored.saturating_mul(1032).saturating_add(1 << 20) {
            return Err(FormatError::Unsupported(format!(
                "node {:?} ({}) claims {} values in {stored} stored bytes",
                self.name,
                self.label,
                data.size()
            )));
        }
        Ok(data)
    }

    pub fn ints(&self) -> Result<Vec<i64>, FormatError> {
        self.sized_data(8)?.read_raw::<i64>().map_err(h5)
    }

    pub fn reals(&self) -> Result<Vec<f64>, FormatError> {
        self.sized_data(8)?.read_raw::<f64>().map_err(h5)
    }

    pub fn string(&self) -> Result<String, FormatError> {
        let bytes = self.sized_data(1)?.read_raw::<i8>().map_err(h5)?;
        let bytes: Vec<u8> = bytes
            .into_iter()
            .map(|b| b as u8)
            .take_while(|&b| b != 0)
            .collect();
        Ok(String::from_utf8_lossy(&bytes).trim().to_string())
    }
}

fn fixed<const N: usize>(s: &str) -> Result<FixedAscii<N>, FormatError> {
    FixedAscii::<N>::from_ascii(s.as_bytes())
        .map_err(|e| FormatError::Unsupported(format!("name {s:?}: {e}")))
}

/// Data a new node holds.
pub enum Data<'a> {
    None,
    I4(&'a [i32], &'a [usize]),
    I8(&'a [i64], &'a [usize]),
    R4(&'a [f32], &'a [usize]),
    R8(&'a [f64], &'a [usize]),
    C1(&'a str),
}

/// Make a node under `parent`.
pub fn create(
    parent: &hdf5::Group,
    name: &str,
    label: &str,
    data: Data<'_>,
) -> Result<hdf5::Group, FormatError> {
    if name.len() > 32 {
        return Err(FormatError::Unsupported(format!(
            "CGNS names are 32 characters at most: {name:?}"
        )));
    }
    let g = parent.create_group(name).map_err(h5)?;
    let kind = match data {
        Data::None => "MT",
        Data::I4(..) => "I4",
        Data::I8(..) => "I8",
        Data::R4(..) => "R4",
        Data::R8(..) => "R8",
        Data::C1(_) => "C1",
    };
    g.new_attr::<FixedAscii<33>>()
        .create("name")
        .map_err(h5)?
        .write_scalar(&fixed::<33>(name)?)
        .map_err(h5)?;
    g.new_attr::<FixedAscii<33>>()
        .create("label")
        .map_err(h5)?
        .write_scalar(&fixed::<33>(label)?)
        .map_err(h5)?;
    g.new_attr::<FixedAscii<3>>()
        .create("type")
        .map_err(h5)?
        .write_scalar(&fixed::<3>(kind)?)
        .map_err(h5)?;
    g.new_attr::<i32>()
        .create("flags")
        .map_err(h5)?
        .write_scalar(&1i32)
        .map_err(h5)?;
    match data {
        Data::None => {}
        Data::I4(v, shape) => {
            g.new_dataset::<i32>()
                .shape(shape)
                .create(" data")
                .map_err(h5)?
                .write_raw(v)
                .map_err(h5)?;
        }
        Data::I8(v, shape) => {
            g.new_dataset::<i64>()
                .shape(shape)
                .create(" data")
                .map_err(h5)?
                .write_raw(v)
                .map_err(h5)?;
        }
        Data::R4(v, shape) => {
            g.new_dataset::<f32>()
                .shape(shape)
                .create(" data")
                .map_err(h5)?
                .write_raw(v)
                .map_err(h5)?;
        }
        Data::R8(v, shape) => {
            g.new_dataset::<f64>()
                .shape(shape)
                .create(" data")
                .map_err(h5)?
                .write_raw(v)
                .map_err(h5)?;
        }
        Data::C1(s) => {
            let bytes: Vec<i8> = s.bytes().map(|b| b as i8).collect();
            g.new_dataset::<i8>()
                .shape([bytes.len()])
                .create(" data")
                .map_err(h5)?
                .write_raw(&bytes)
                .map_err(h5)?;
        }
    }
    Ok(g)
}
