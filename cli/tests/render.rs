//! `meshmorph render` through the binary: the PNG's pixels are the colour map's
//! colours where the cells are and white where none is, the colour bar runs from the
//! map's low end to its high end; the SVG, drawn by headless Chromium (an
//! independent renderer), shows the same pixels with no console error; a clip shows
//! the cell behind the one in front; inverted cells are outlined and counted.

use std::path::{Path, PathBuf};

#[allow(dead_code)]
mod common;
use common::{chromium, chromium_load, meshmorph, root, s};

/// Two unit quads side by side in z = 0, cell values 0 and 1.
const TWO_QUADS: &str = "# vtk DataFile Version 4.2
two quads
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 6 double
0 0 0  1 0 0  2 0 0  0 1 0  1 1 0  2 1 0
CELLS 2 10
4 0 1 4 3
4 1 2 5 4
CELL_TYPES 2
9
9
CELL_DATA 2
SCALARS v double 1
LOOKUP_TABLE default
0 1
";

/// Two unit hexahedra along x, cell values 0 (x in [0, 1]) and 1.
const TWO_HEXES: &str = "# vtk DataFile Version 4.2
two hexes
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 12 double
0 0 0  1 0 0  1 1 0  0 1 0  0 0 1  1 0 1  1 1 1  0 1 1
2 0 0  2 1 0  2 0 1  2 1 1
CELLS 2 18
8 0 1 2 3 4 5 6 7
8 1 8 9 2 5 10 11 6
CELL_TYPES 2
12
12
CELL_DATA 2
SCALARS v double 1
LOOKUP_TABLE default
0 1
";

const VIRIDIS_LOW: [u8; 3] = [0x44, 0x01, 0x54];
const VIRIDIS_HIGH: [u8; 3] = [0xfd, 0xe7, 0x25];
const WHITE: [u8; 3] = [255, 255, 255];

/// RGB rows of a PNG, decoded by the png crate.
struct Image {
    width: usize,
    rgb: Vec<[u8; 3]>,
}

impl Image {
    fn decode(bytes: &[u8]) -> Image {
        let mut decoder = png::Decoder::new(bytes);
        decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = decoder.read_info().expect("png header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("png frame");
        let channels = info.color_type.samples();
        let rgb = buf[..info.buffer_size()]
            .chunks(channels)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        Image {
            width: info.width as usize,
            rgb,
        }
    }

    fn at(&self, x: usize, y: usize) -> [u8; 3] {
        self.rgb[y * self.width + x]
    }
}

fn near(a: [u8; 3], b: [u8; 3], tolerance: u8) -> bool {
    a.iter().zip(b).all(|(p, q)| p.abs_diff(q) <= tolerance)
}

/// Where a 400x200 picture of the two quads puts things: the drawing area is
/// x 12..278 (the colour bar's 110 pixels kept free at the right), the 2:1 mesh
/// fills its width, 133 pixels tall and centred: cell 0 is centred at (78, 100),
/// cell 1 at (211, 100); the bar is x 300..318, y 34..180.
const CELL0: (usize, usize) = (78, 100);
const CELL1: (usize, usize) = (211, 100);
const BAR_X: usize = 309;

fn check_two_quads(img: &Image, tolerance: u8) {
    assert!(
        near(img.at(CELL0.0, CELL0.1), VIRIDIS_LOW, tolerance),
        "{:?}",
        img.at(CELL0.0, CELL0.1)
    );
    assert!(
        near(img.at(CELL1.0, CELL1.1), VIRIDIS_HIGH, tolerance),
        "{:?}",
        img.at(CELL1.0, CELL1.1)
    );
    // No cell above the mesh, nor between it and the bar.
    assert_eq!(img.at(CELL0.0, 15), WHITE);
    assert_eq!(img.at(290, 100), WHITE);
    // The bar: the map's low end at the bottom, its high end at the top, three
    // pixels in (2 % along the map, where viridis's red climbs 15 levels).
    let (low, high) = (img.at(BAR_X, 177), img.at(BAR_X, 37));
    assert!(near(low, VIRIDIS_LOW, 8), "{low:?}");
    assert!(near(high, VIRIDIS_HIGH, 20), "{high:?}");
}

/// The two quads written to `dir` and drawn to `out` at 400x200 by their array v.
fn render_two_quads(dir: &Path, out: &Path) {
    let mesh = dir.join("quads.vtk");
    std::fs::write(&mesh, TWO_QUADS).expect("write");
    let r = meshmorph(&[
        "render",
        s(&mesh),
        "-o",
        s(out),
        "--color",
        "v",
        "--size",
        "400x200",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn png_pixels_are_the_cells_colours() {
    let dir = tempfile::tempdir().expect("tmp");
    let png = dir.path().join("quads.png");
    render_two_quads(dir.path(), &png);
    let img = Image::decode(&std::fs::read(&png).expect("png"));
    assert_eq!((img.width, img.rgb.len()), (400, 400 * 200));
    check_two_quads(&img, 0);
}

#[test]
fn svg_drawn_by_chromium_shows_the_same_pixels() {
    let dir = tempfile::tempdir().expect("tmp");
    let svg = dir.path().join("quads.svg");
    render_two_quads(dir.path(), &svg);
    let text = std::fs::read_to_string(&svg).expect("svg");
    assert!(
        text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"200\"")
    );
    // A title is text, escaped.
    let titled = dir.path().join("titled.svg");
    let mesh = dir.path().join("quads.vtk");
    let r = meshmorph(&[
        "render",
        s(&mesh),
        "-o",
        s(&titled),
        "--title",
        "Two <quads>",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let titled = std::fs::read_to_string(&titled).expect("svg");
    assert!(titled.contains(">Two &lt;quads&gt;</text>"), "{titled}");
    let Some(browser) = chromium() else { return };
    let shot = dir.path().join("shot.png");
    let loaded = chromium_load(
        &browser,
        &svg,
        dir.path(),
        &[
            "--window-size=400,200",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    assert!(loaded.console.is_empty(), "console: {:?}", loaded.console);
    let img = Image::decode(&std::fs::read(&shot).expect("screenshot"));
    assert_eq!(
        (img.width, img.rgb.len()),
        (400, 400 * 200),
        "screenshot size"
    );
    // Chromium draws the same SVG with its own rasteriser (Skia, its colour
    // management): the colours agree to a few levels.
    check_two_quads(&img, 3);
}

#[test]
fn a_clip_shows_the_cell_behind() {
    let dir = tempfile::tempdir().expect("tmp");
    let mesh = dir.path().join("hexes.vtk");
    std::fs::write(&mesh, TWO_HEXES).expect("write");
    let centre = |extra: &[&str]| {
        let png = dir.path().join("hexes.png");
        let mut args = vec![
            "render",
            s(&mesh),
            "-o",
            s(&png),
            "--color",
            "v",
            "--view",
            "x",
            "--size",
            "300x200",
        ];
        args.extend_from_slice(extra);
        let r = meshmorph(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let img = Image::decode(&std::fs::read(&png).expect("png"));
        // From +x the mesh is the unit square y, z in [0, 1]: drawn square, centred
        // in x 12..178, y 12..188.
        img.at(95, 100)
    };
    // From +x, cell 1's end face; with x <= 1 kept, cell 0's.
    assert_eq!(centre(&[]), VIRIDIS_HIGH);
    assert_eq!(centre(&["--clip", "x=1"]), VIRIDIS_LOW);
    assert_eq!(centre(&["--clip", "x>1"]), VIRIDIS_HIGH);
    let r = meshmorph(&[
        "render",
        s(&mesh),
        "-o",
        s(&dir.path().join("none.png")),
        "--clip",
        "x>5",
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no cells to draw"));
}

#[test]
fn inverted_cells_are_outlined_in_red() {
    let dir = tempfile::tempdir().expect("tmp");
    let mesh = dir.path().join("tets.vtk");
    std::fs::write(
        &mesh,
        "# vtk DataFile Version 4.2\ntwo tets\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 double\n\
         0 0 0  1 0 0  0 1 0  0 0 1  1 1 1\nCELLS 2 10\n4 0 1 2 3\n4 1 3 2 4\nCELL_TYPES 2\n10\n10\n",
    )
    .expect("write");
    let svg = dir.path().join("tets.svg");
    let r = meshmorph(&["render", s(&mesh), "-o", s(&svg), "--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).expect("json");
    assert_eq!(v["inverted"], 1);
    assert_eq!(v["inverted_drawn"], 1);
    let text = std::fs::read_to_string(&svg).expect("svg");
    assert!(text.contains("stroke=\"#e60000\""), "{text}");
    assert!(String::from_utf8_lossy(&r.stderr).contains("1 inverted cells outlined in red"));
}

#[test]
fn a_morph_output_colours_by_its_displacement() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("plate.vtu");
    let report = dir.path().join("report.json");
    let ex = root().join("examples/hole2d");
    let r = meshmorph(&[
        "morph",
        s(&ex.join("plate_with_hole.msh")),
        "-o",
        s(&out),
        "--motion",
        s(&ex.join("motion.toml")),
        "--report",
        s(&report),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("report")).expect("json");
    let r = meshmorph(&[
        "render",
        s(&out),
        "-o",
        "-",
        "--format",
        "png",
        "--color",
        "displacement",
        "--json",
    ]);
    // --json and a picture on standard output cannot share it: refused.
    assert_ne!(r.status.code(), Some(0));
    let png: PathBuf = dir.path().join("plate.png");
    let r = meshmorph(&[
        "render",
        s(&out),
        "-o",
        s(&png),
        "--color",
        "displacement",
        "--json",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).expect("json");
    let largest = report["max_displacement"]
        .as_f64()
        .expect("max_displacement");
    let hi = v["range"][1].as_f64().expect("range");
    assert!(
        (hi - largest).abs() <= 1e-12 * largest.max(1.0),
        "{hi} vs {largest}"
    );
    assert_eq!(v["range"][0], 0.0);
}

/// A page loads in headless Chromium with no console line, and its pictures are
/// decoded: the screenshot holds the colour map's colours, not only text.
fn check_page(page: &Path, scratch: &Path, pictures: usize) -> String {
    let html = std::fs::read_to_string(page).expect("html");
    assert_eq!(
        html.matches("<img src=\"data:image/svg+xml;base64,")
            .count(),
        pictures,
        "pictures in {}",
        page.display()
    );
    assert!(
        !html.contains("http://")
            || html.matches("http://").count()
                == html.matches("http://www.w3.org/2000/svg").count()
    );
    let Some(browser) = chromium() else {
        return html;
    };
    let loaded = chromium_load(&browser, page, scratch, &["--dump-dom"]);
    assert!(loaded.console.is_empty(), "console: {:?}", loaded.console);
    assert_eq!(loaded.dom.matches("<figure>").count(), pictures);
    let shot = scratch.join("page.png");
    chromium_load(
        &browser,
        page,
        scratch,
        &[
            "--window-size=1600,1200",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    let img = Image::decode(&std::fs::read(&shot).expect("screenshot"));
    // Viridis's dark end (scaled Jacobian's and displacement's least) is drawn.
    let dark = img
        .rgb
        .iter()
        .filter(|p| near(**p, VIRIDIS_LOW, 24))
        .count();
    assert!(
        dark > 100,
        "{dark} pixels near viridis's low end in {}",
        page.display()
    );
    html
}

#[test]
fn morph_html_report_shows_before_after_and_the_figures() {
    let dir = tempfile::tempdir().expect("tmp");
    let page = dir.path().join("report.html");
    let ex = root().join("examples/hole2d");
    let r = meshmorph(&[
        "morph",
        s(&ex.join("plate_with_hole.msh")),
        "-o",
        s(&dir.path().join("plate.vtu")),
        "--motion",
        s(&ex.join("motion.toml")),
        "--html",
        s(&page),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let html = check_page(&page, dir.path(), 3);
    for caption in [
        "Before: scaled Jacobian",
        "After: scaled Jacobian",
        "Displacement magnitude",
    ] {
        assert!(
            html.contains(&format!("<figcaption>{caption}</figcaption>")),
            "{caption}"
        );
    }
    assert!(html.contains("<svg class=\"hist\""));
    assert!(html.contains("<tr><th>method</th><td>rbf</td></tr>"));
    assert!(html.contains("<tr><th>quality_after.inverted</th><td>0</td></tr>"));
}

#[test]
fn study_and_audit_pages_carry_pictures() {
    let dir = tempfile::tempdir().expect("tmp");
    let ex = root().join("examples/rotating_block");
    let study = dir.path().join("study.html");
    let r = meshmorph(&[
        "study",
        s(&ex.join("block2d.vtk")),
        "--motion",
        s(&ex.join("motion.toml")),
        "--methods",
        "rbf,quaternion",
        "--scale",
        "0:1:2",
        "--html",
        s(&study),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let html = check_page(&study, dir.path(), 2);
    assert!(
        html.contains("<figcaption>rbf at extent 1: ")
            && html.contains("<figcaption>quaternion at extent 1: ")
    );

    let audit = dir.path().join("audit.html");
    let r = meshmorph(&[
        "audit",
        s(&root().join("examples/hole3d/block_with_cavity.msh")),
        s(&root().join("examples/hole2d/plate_with_hole.msh")),
        "--html",
        s(&audit),
        "--pictures",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let html = check_page(&audit, dir.path(), 2);
    // The volume is cut through its worst cell, which is then in sight.
    assert!(html.contains("through the worst cell"), "cut");
    let r = meshmorph(&[
        "audit",
        s(&root().join("fixtures/bracket.bdf")),
        "--pictures",
    ]);
    assert_eq!(r.status.code(), Some(2), "--pictures needs --html");
}
