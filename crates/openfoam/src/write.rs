//! [`Mesh`] -> polyMesh files.
//!
//! Faces come from the 3D cells ([`meshmorph_core::faces::face_table`]): each face
//! once, its nodes outward from its owner, the owner the lower-numbered of its two
//! cells. OpenFOAM's order follows: internal faces first, sorted by owner and then
//! by neighbour (upper-triangular), then each patch's faces together.
//!
//! Patches come from the mesh's surface cells lying on the boundary: a surface
//! cell's patch is the first cell set (by name) holding it and only surface cells,
//! else its face group (`openfoam:patch_type` is not a group; `gmsh:physical`,
//! `property_id` or `fluent:zone` are) as `patch_N`. Boundary faces no surface cell
//! covers go to `defaultFaces`. A patch's type is the one `openfoam:patch_type`
//! states (a mesh read from OpenFOAM), else `patch`. Cell sets of volume cells
//! become cellZones, point sets pointZones.

use std::collections::BTreeMap;
use std::io::Write;

use meshmorph_core::faces::{face_key, face_table, FaceKey};
use meshmorph_core::text::round_trip_real as real;
use meshmorph_core::{FormatError, Mesh};

use crate::model::patch_type_name;
use crate::PATCH_TYPE;

/// One polyMesh file, by name (`points`, `faces.gz`), and its bytes.
pub type PolyMeshFile = (String, Vec<u8>);

const BANNER: &str =
    "/*--------------------------------*- C++ -*----------------------------------*\\\n\
  =========                 |\n\
  \\\\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox\n\
   \\\\    /   O peration     |\n\
    \\\\  /    A nd           | Written by meshmorph\n\
     \\\\/     M anipulation  |\n\
\\*---------------------------------------------------------------------------*/\n";
const RULE: &str =
    "// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //\n";
const END: &str =
    "\n// ************************************************************************* //\n";

/// A FoamFile header for a polyMesh file.
pub fn header(binary: bool, class: &str, object: &str, note: Option<&str>) -> String {
    let mut h = format!(
        "{BANNER}FoamFile\n{{\n    version     2.0;\n    format      {};\n    arch        \"LSB;label=32;scalar=64\";\n    class       {class};\n",
        if binary { "binary" } else { "ascii" }
    );
    if let Some(n) = note {
        h.push_str(&format!("    note        \"{n}\";\n"));
    }
    h.push_str(&format!(
        "    location    \"constant/polyMesh\";\n    object      {object};\n}}\n{RULE}\n"
    ));
    h
}

/// The body of a `points` file: the count and the list, ASCII or binary with
/// scalars of `scalar_bytes`.
pub fn points_body(points: &[[f64; 3]], binary: bool, scalar_bytes: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(points.len() * if binary { 3 * scalar_bytes } else { 40 });
    let _ = write!(out, "{}\n(", points.len());
    if binary {
        for p in points {
            for &c in p {
                match scalar_bytes {
                    4 => out.extend((c as f32).to_le_bytes()),
                    _ => out.extend(c.to_le_bytes()),
                }
            }
        }
        out.extend(b")\n");
    } else {
        out.push(b'\n');
        for p in points {
            let _ = writeln!(out, "({} {} {})", real(p[0]), real(p[1]), real(p[2]));
        }
        out.extend(b")\n");
    }
    out
}

fn label_list(out: &mut Vec<u8>, labels: &[u32], binary: bool) {
    let _ = write!(out, "{}\n(", labels.len());
    if binary {
        for &l in labels {
            out.extend((l as i32).to_le_bytes());
        }
        out.extend(b")\n");
    } else {
        out.push(b'\n');
        for &l in labels {
            let _ = writeln!(out, "{l}");
        }
        out.extend(b")\n");
    }
}

/// Gzip `bytes`.
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    let _ = e.write_all(bytes);
    e.finish().unwrap_or_default()
}

struct PatchOut {
    name: String,
    kind: &'static str,
    faces: Vec<u32>,
}

/// The polyMesh files of `mesh` (see the module doc), and what the writer chose
/// that a user should hear of.
pub fn write_polymesh(
    mesh: &Mesh,
    binary: bool,
    compress: bool,
) -> Result<(Vec<PolyMeshFile>, Vec<String>), FormatError> {
    let mut notes = Vec::new();
    let mut volume: Vec<(usize, usize)> = Vec::new();
    let mut cell_ref: Vec<(usize, usize)> = Vec::with_capacity(mesh.cell_count());
    let mut surface: Vec<usize> = Vec::new();
    let mut label_of = vec![u32::MAX; mesh.cell_count()];
    let mut gi = 0usize;
    let mut quadratic = 0usize;
    for (b, block) in mesh.cells().iter().enumerate() {
        let t = block.cell_type();
        for i in 0..block.len() {
            cell_ref.push((b, i));
            match t.dimension() {
                3 => {
                    label_of[gi] = volume.len() as u32;
                    volume.push((b, i));
                    if t.corner_count() != t.node_count() {
                        quadratic += 1;
                    }
                }
                2 => surface.push(gi),
                _ => {}
            }
            gi += 1;
        }
    }
    if volume.is_empty() {
        return Err(FormatError::Unsupported(
            "an OpenFOAM mesh is made of 3D cells, and this mesh has none (a 2D mesh must be \
             extruded one cell thick first)"
                .into(),
        ));
    }
    if mesh.points().len() >= i32::MAX as usize || volume.len() >= i32::MAX as usize {
        return Err(FormatError::Unsupported(
            "more than 2^31 points or cells: OpenFOAM's 32-bit labels cannot number them".into(),
        ));
    }
    if quadratic > 0 {
        notes.push(format!(
            "{quadratic} quadratic cells written on their corners (OpenFOAM cells are linear); \
             their mid-side nodes stay as unused points"
        ));
    }
    let table = face_table(mesh, &volume, 3).map_err(|e| {
        FormatError::Unsupported(format!(
            "a face of cell {} is shared by {} cells; OpenFOAM faces join two",
            e.cell, e.count
        ))
    })?;

    // Patches, in the order their first surface cell comes.
    let sets: Vec<(&String, &Vec<usize>)> = mesh
        .cell_sets()
        .iter()
        .filter(|(_, cells)| {
            cells
                .iter()
                .all(|&c| mesh.cells()[cell_ref[c].0].cell_type().dimension() == 2)
        })
        .collect();
    let mut set_of = vec![usize::MAX; mesh.cell_count()];
    for (s, (_, cells)) in sets.iter().enumerate().rev() {
        for &c in cells.iter() {
            set_of[c] = s;
        }
    }
    let group_field = [
        "gmsh:physical",
        meshmorph_core::names::PROPERTY_ID,
        meshmorph_core::names::FLUENT_ZONE,
    ]
    .into_iter()
    .find_map(|n| mesh.cell_field(n));
    let type_field = mesh.cell_field(PATCH_TYPE);
    let mut patches: Vec<PatchOut> = Vec::new();
    let mut patch_by_name: BTreeMap<String, usize> = BTreeMap::new();
    let mut patch_of_face: BTreeMap<FaceKey, usize> = BTreeMap::new();
    for &c in &surface {
        let name = match set_of[c] {
            usize::MAX => match group_field {
                Some(f) => format!("patch_{}", f.values.get_f64(c) as i64),
                None => continue,
            },
            s => sets[s].0.clone(),
        };
        let kind = type_field
            .and_then(|f| patch_type_name(f.values.get_f64(c) as i64))
            .unwrap_or("patch");
        let p = *patch_by_name.entry(name.clone()).or_insert_with(|| {
            patches.push(PatchOut {
                name,
                kind,
                faces: Vec::new(),
            });
            patches.len() - 1
        });
        let (b, i) = cell_ref[c];
        let nodes: Vec<u32> = mesh.cells()[b].cell(i).iter().map(|&n| n as u32).collect();
        patch_of_face.insert(face_key(&nodes), p);
    }
    let default = patches.len();
    patches.push(PatchOut {
        name: "defaultFaces".into(),
        kind: "patch",
        faces: Vec::new(),
    });
    let mut internal: Vec<u32> = Vec::new();
    for f in 0..table.len() {
        if table.is_internal(f) {
            internal.push(f as u32);
        } else {
            let p = patch_of_face
                .get(&face_key(table.face(f)))
                .copied()
                .unwrap_or(default);
            patches[p].faces.push(f as u32);
        }
    }
    let covered: usize = patches[..default].iter().map(|p| p.faces.len()).sum();
    if covered < patch_of_face.len() {
        notes.push(format!(
            "{} surface cells lie on no boundary face of the volume cells: not written",
            patch_of_face.len() - covered
        ));
    }
    internal.sort_by_key(|&f| (table.owner[f as usize], table.neighbour[f as usize]));
    let order: Vec<u32> = internal
        .iter()
        .copied()
        .chain(patches.iter().flat_map(|p| p.faces.iter().copied()))
        .collect();

    // The files.
    let nfaces = order.len();
    let note = format!(
        "nPoints:{}  nCells:{}  nFaces:{nfaces}  nInternalFaces:{}",
        mesh.points().len(),
        volume.len(),
        internal.len()
    );
    let mut files: Vec<PolyMeshFile> = Vec::new();
    let mut points = header(binary, "vectorField", "points", None).into_bytes();
    points.extend(points_body(mesh.points(), binary, 8));
    files.push(("points".into(), points));

    let mut faces = header(
        binary,
        if binary {
            "faceCompactList"
        } else {
            "faceList"
        },
        "faces",
        None,
    )
    .into_bytes();
    if binary {
        let mut offsets = Vec::with_capacity(nfaces + 1);
        let mut nodes = Vec::new();
        offsets.push(0u32);
        for &f in &order {
            nodes.extend_from_slice(table.face(f as usize));
            offsets.push(nodes.len() as u32);
        }
        label_list(&mut faces, &offsets, true);
        label_list(&mut faces, &nodes, true);
    } else {
        let _ = write!(faces, "{nfaces}\n(\n");
        for &f in &order {
            let nodes = table.face(f as usize);
            let list: Vec<String> = nodes.iter().map(|n| n.to_string()).collect();
            let _ = writeln!(faces, "{}({})", nodes.len(), list.join(" "));
        }
        faces.extend(b")\n");
    }
    files.push(("faces".into(), faces));

    let owner: Vec<u32> = order.iter().map(|&f| table.owner[f as usize]).collect();
    let neighbour: Vec<u32> = internal
        .iter()
        .map(|&f| table.neighbour[f as usize])
        .collect();
    for (name, list) in [("owner", &owner), ("neighbour", &neighbour)] {
        let mut bytes = header(binary, "labelList", name, Some(&note)).into_bytes();
        label_list(&mut bytes, list, binary);
        files.push((name.into(), bytes));
    }

    let written: Vec<&PatchOut> = patches.iter().filter(|p| !p.faces.is_empty()).collect();
    let mut boundary = header(false, "polyBoundaryMesh", "boundary", None).into_bytes();
    let _ = write!(boundary, "{}\n(\n", written.len());
    let mut start = internal.len();
    for p in &written {
        let _ = write!(
            boundary,
            "    {}\n    {{\n        type            {};\n        nFaces          {};\n        startFace       {start};\n    }}\n",
            p.name,
            p.kind,
            p.faces.len()
        );
        start += p.faces.len();
    }
    boundary.extend(b")\n");
    files.push(("boundary".into(), boundary));

    // Zones.
    let cell_zones: Vec<(&String, Vec<u32>)> = mesh
        .cell_sets()
        .iter()
        .filter_map(|(name, cells)| {
            let labels: Option<Vec<u32>> = cells
                .iter()
                .map(|&c| Some(label_of[c]).filter(|&l| l != u32::MAX))
                .collect();
            labels.filter(|l| !l.is_empty()).map(|l| (name, l))
        })
        .collect();
    let point_zones: Vec<(&String, Vec<u32>)> = mesh
        .point_sets()
        .iter()
        .map(|(name, points)| (name, points.iter().map(|&p| p as u32).collect()))
        .collect();
    for (file, kind, key, zones) in [
        ("cellZones", "cellZone", "cellLabels", &cell_zones),
        ("pointZones", "pointZone", "pointLabels", &point_zones),
    ] {
        if zones.is_empty() {
            continue;
        }
        let mut bytes = header(binary, "regIOobject", file, None).into_bytes();
        let _ = write!(bytes, "{}\n(\n", zones.len());
        for (name, labels) in zones {
            let _ = write!(
                bytes,
                "{name}\n{{\n    type {kind};\n    {key} List<label> "
            );
            label_list(&mut bytes, labels, binary);
            bytes.extend(b";\n}\n");
        }
        bytes.extend(b")\n");
        files.push((file.into(), bytes));
    }
    for (name, bytes) in &mut files {
        bytes.extend(END.as_bytes());
        if compress {
            *bytes = gzip(bytes);
            name.push_str(".gz");
        }
    }
    Ok((files, notes))
}
