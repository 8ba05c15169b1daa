//! Node edits the CGNS tests share.

/// The zone made structured, of the sizes given (its coordinates left as they are).
pub fn structured<T: hdf5::H5Type>(zone: &hdf5::Group, sizes: &[T], shape: &[usize]) {
    let t = zone.group("ZoneType").expect("type");
    t.unlink(" data").expect("unlink");
    let bytes: Vec<i8> = b"Structured".iter().map(|&b| b as i8).collect();
    t.new_dataset::<i8>()
        .shape([bytes.len()])
        .create(" data")
        .expect("dataset")
        .write_raw(&bytes)
        .expect("write");
    zone.unlink(" data").expect("unlink");
    zone.new_dataset::<T>()
        .shape(shape)
        .create(" data")
        .expect("dataset")
        .write_raw(sizes)
        .expect("write");
}
