//! Read a deck and print what it holds: `cargo run --example read_deck -- deck.bdf`.
fn main() {
    for path in std::env::args().skip(1) {
        match meshmorph_nastran::read_bulk_data_file(std::path::Path::new(&path)) {
            Ok(m) => {
                let mesh = meshmorph_nastran::bulk_data_to_mesh(&m);
                println!(
                    "{path}: {} grids, {} elements, {} coords, unsupported {:?}, mesh {:?}",
                    m.grids.len(),
                    m.elements.len(),
                    m.coords.len(),
                    m.unsupported_counts(),
                    mesh.map(|m| m.cell_counts())
                );
            }
            Err(e) => println!("{e}"),
        }
    }
}
