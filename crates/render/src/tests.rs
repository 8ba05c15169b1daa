use crate::testutil::{cube, pixel, two_quads};
use crate::*;

fn options(width: u32, height: u32) -> Options {
    Options {
        width,
        height,
        ..Options::default()
    }
}

#[test]
fn cells_take_the_map_colour_at_their_value() {
    let colouring = Colouring::Cells {
        label: "v".into(),
        values: vec![0.0, 1.0],
    };
    let pic = draw(&two_quads(), &colouring, &[], &options(400, 200)).expect("draw");
    let rgba = pic.rgba().expect("pixels");
    // Drawing area: x in [12, 400 - 12 - 110], fitted 2:1, so the quads span
    // x 12..278, y 33..166 (centred): cell 0 around x 78, cell 1 around x 211.
    assert_eq!(pixel(&rgba, 400, 78, 100), [0x44, 0x01, 0x54]);
    assert_eq!(pixel(&rgba, 400, 211, 100), [0xfd, 0xe7, 0x25]);
    // Background above the mesh.
    assert_eq!(pixel(&rgba, 400, 78, 10), [255, 255, 255]);
    // The bar's bottom is the map's low end, its top the high end.
    let (x, top, bottom) = crate::svg::bar_box(400.0, 200.0, false);
    // Two pixels in from each end the bar shows the map where it stands.
    let bx = (x + 9.0) as u32;
    let map = ColourMap::default();
    for y in [bottom as u32 - 2, top as u32 + 2] {
        let t = f64::from(bottom - (y as f32 + 0.5)) / f64::from(bottom - top);
        let want = map.at(t);
        let got = pixel(&rgba, 400, bx, y);
        let near = got
            .iter()
            .zip([want.0, want.1, want.2])
            .all(|(p, q)| p.abs_diff(q) <= 4);
        assert!(near, "bar at y {y} (t {t:.3}): {got:?}, map {want:?}");
    }
    assert_eq!(map.at(0.0), Rgb(0x44, 0x01, 0x54));
}

#[test]
fn a_cube_from_the_side_shows_one_full_face() {
    let view = View::Axis {
        axis: 0,
        negative: false,
    };
    let pic = draw(
        &cube(),
        &Colouring::Plain,
        &[],
        &Options {
            view,
            ..options(100, 100)
        },
    )
    .expect("draw");
    // Culled: only the +x face faces the eye.
    assert_eq!(pic.shapes.len(), 1);
    let rgba = pic.rgba().expect("pixels");
    let plain = Rgb::PLAIN;
    assert_eq!(pixel(&rgba, 100, 50, 50), [plain.0, plain.1, plain.2]);
    assert_eq!(pixel(&rgba, 100, 5, 50), [255, 255, 255]);
}

#[test]
fn an_oblique_view_shades_three_faces_differently() {
    let view = "30,20".parse().expect("view");
    let pic = draw(
        &cube(),
        &Colouring::Plain,
        &[],
        &Options {
            view,
            ..options(200, 200)
        },
    )
    .expect("draw");
    assert_eq!(pic.shapes.len(), 3);
    let mut fills: Vec<Rgb> = pic.shapes.iter().filter_map(|s| s.fill).collect();
    fills.dedup();
    assert_eq!(fills.len(), 3, "{fills:?}");
}

#[test]
fn marked_cells_are_outlined_and_counted() {
    let pic = draw(&two_quads(), &Colouring::Plain, &[1, 7], &options(200, 100)).expect("draw");
    assert_eq!((pic.marked, pic.marked_drawn), (1, 1));
    assert_eq!(pic.shapes[1].stroke, Some((Rgb::MARK, 2.0)));
}

#[test]
fn a_clip_that_keeps_nothing_is_an_error() {
    let clip = "x>5".parse().expect("clip");
    let err = draw(
        &cube(),
        &Colouring::Plain,
        &[],
        &Options {
            clip: Some(clip),
            ..options(100, 100)
        },
    );
    assert_eq!(err, Err(RenderError::NothingToDraw));
}

#[test]
fn wrong_field_length_and_size_are_errors() {
    let c = Colouring::Points {
        label: "d".into(),
        values: vec![1.0],
    };
    assert!(matches!(
        draw(&two_quads(), &c, &[], &options(100, 100)),
        Err(RenderError::FieldLength {
            got: 1,
            want: 6,
            ..
        })
    ));
    assert!(matches!(
        draw(&two_quads(), &Colouring::Plain, &[], &options(100_000, 100)),
        Err(RenderError::Size { .. })
    ));
}

#[test]
fn svg_is_one_path_per_face_with_the_legend() {
    let colouring = Colouring::Cells {
        label: "a<b".into(),
        values: vec![0.0, 2.0],
    };
    let pic = draw(
        &two_quads(),
        &colouring,
        &[],
        &Options {
            title: Some("T & U".into()),
            ..options(300, 200)
        },
    )
    .expect("draw");
    let svg = pic.svg();
    assert_eq!(svg.matches("<path ").count(), 2);
    assert!(svg.contains("fill=\"#440154\"") && svg.contains("fill=\"#fde725\""));
    assert!(svg.contains(">a&lt;b</text>") && svg.contains(">T &amp; U</text>"));
    assert!(svg.contains(">2</text>") && svg.contains(">0</text>"));
}
