//! Tests of `xml.rs`: the skipped array text, appended data found where it is, and
//! the fuzzer's regressions (a file of their own: they write files).

/// A triangle's VTU with raw appended data (UInt64 headers), and `after` between
/// `</AppendedData>` and `</VTKFile>`.
fn raw_appended_triangle(after: &str) -> Vec<u8> {
    let mut text = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid><Piece NumberOfPoints=\"3\" NumberOfCells=\"1\">\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"/></Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"80\"/><DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"112\"/><DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"128\"/></Cells>\n</Piece></UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_",
    )
    .into_bytes();
    let mut array = |bytes: &[u8]| {
        text.extend((bytes.len() as u64).to_le_bytes());
        text.extend(bytes);
    };
    let points: Vec<u8> = [0.0f64, 0.0, 0.0, 2.5, 0.0, 0.0, 0.0, -1.5, 7.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    array(&points);
    array(
        &[0i64, 2, 1]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect::<Vec<_>>(),
    );
    array(&3i64.to_le_bytes());
    array(&[5u8]);
    text.extend(format!("\n</AppendedData>{after}\n</VTKFile>\n").into_bytes());
    text
}

/// The triangle both test files hold: its points and its one cell, in order.
fn assert_is_the_triangle(grid: &crate::VtkGrid) {
    assert_eq!(
        grid.points,
        [[0.0, 0.0, 0.0], [2.5, 0.0, 0.0], [0.0, -1.5, 7.0]]
    );
    assert_eq!(grid.cells.connectivity, [0, 2, 1]);
    assert_eq!(grid.cells.offsets, [0, 3]);
    assert_eq!(grid.cells.types, [5]);
}

/// Appended data is looked for at the file's end; one that a comment follows is
/// found by the parse instead, in a file and in memory alike.
#[test]
fn appended_data_is_found_where_it_is_not_last() {
    for after in ["", "\n<!-- written by hand -->"] {
        let data = raw_appended_triangle(after);
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = dir.path().join("triangle.vtu");
        std::fs::write(&path, &data).expect("the file written");
        for grid in [
            super::read_xml_file(&path).expect("the file read"),
            super::read_xml(&data).expect("the bytes read"),
        ] {
            assert_is_the_triangle(&grid);
        }
    }
}

/// An array's text is stepped over to its end tag: what follows it (VTK's
/// `InformationKey` children, the next array) is still read.
#[test]
fn inline_arrays_are_read_around_the_skipped_text() {
    let text = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n<UnstructuredGrid><Piece NumberOfPoints=\"3\" NumberOfCells=\"1\">\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n0 0 0 2.5 0 0\n0 -1.5 7\n<InformationKey name=\"L2_NORM_RANGE\" location=\"vtkDataArray\" length=\"2\"><Value index=\"0\">0</Value></InformationKey>\n</DataArray></Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\"><![CDATA[0 2 1]]></DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\"> 3 </DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">5</DataArray></Cells>\n</Piece></UnstructuredGrid>\n</VTKFile>\n";
    let grid = super::read_xml(text.as_bytes()).expect("the bytes read");
    assert_is_the_triangle(&grid);
}

/// Found by cargo fuzz: appended base64 with a zlib header whose block count
/// was garbage looped over that count.
#[test]
fn regression_fuzz_huge_block_count_is_an_error_not_a_hang() {
    let mut text = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n<UnstructuredGrid><Piece NumberOfPoints=\"1\" NumberOfCells=\"0\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"/></Points></Piece></UnstructuredGrid>\n<AppendedData encoding=\"base64\">_",
    );
    // Block count 2^56: eight bytes, then a few more, base64.
    text.push_str("AAAAAAAAAAEAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA=");
    text.push_str("\n</AppendedData>\n</VTKFile>\n");
    let start = std::time::Instant::now();
    assert!(super::read_xml(text.as_bytes()).is_err());
    assert!(start.elapsed().as_secs() < 5);
}

/// Found by cargo fuzz: a compressed block's size near 2^64 in appended base64
/// overflowed the count of characters to decode (the fuzzer's file, kept as a
/// seed).
#[test]
fn regression_fuzz_huge_block_size_is_an_error_not_an_overflow() {
    assert_own_error(include_bytes!(
        "../../../fuzz/seeds/vtk_xml_read/regression-appended-base64-size-overflow"
    ));
}

/// Found by cargo fuzz: compressed block sizes in a header whose sum overflowed
/// (a panic with overflow checks, a wrapped size without), now the reader's error.
#[test]
fn regression_fuzz_block_size_sum_overflow_is_an_error() {
    assert_own_error(include_bytes!(
        "../../../fuzz/seeds/vtk_xml_read/regression-zlib-block-size-sum-overflow"
    ));
}

/// `data` is refused with the reader's own error. The decoders run on threads whose
/// panics become errors: the error must not be a caught panic.
fn assert_own_error(data: &[u8]) {
    let read = <crate::XmlVtkFormat as meshmorph_core::MeshFormat>::read(
        &crate::XmlVtkFormat::UNSTRUCTURED,
        meshmorph_core::Input { path: None, data },
    );
    let message = read.expect_err("a bad header").to_string();
    assert!(!message.contains("panicked"), "{message}");
}
