//! Large buffers a reader fills once: reserved fallibly (a size read in a file that
//! the machine cannot hold is an error, not an abort) and advised to transparent huge
//! pages.
//!
//! A process touches each page of the arrays it reads into for the first time, and
//! on Linux every 4 KiB page is a fault and a zeroing: about 0.6 ms a megabyte on
//! this machine, a third of a million-tetrahedron VTU read (`perf record`:
//! `clear_page` and the fault path). After `madvise(MADV_HUGEPAGE)` one fault maps
//! and zeroes 2 MiB: 32 MB filled in 2-7 ms instead of 16-19 ms here. numpy advises
//! every array of 4 MiB or more the same way (`numpy/core/src/multiarray/alloc.c`,
//! since 1.16; the same threshold is kept here), which meshio's reads had and ours
//! did not.
//!
//! The advice is only advice: where transparent huge pages are off, or the system is
//! not Linux, nothing changes. Where the kernel's `defrag` setting is `madvise` a
//! fault may compact memory first, which numpy accepts too.

use std::collections::TryReserveError;

/// Buffers of at least this many bytes are advised (numpy's threshold).
pub const ADVISED_FROM: usize = 4 << 20;

/// An empty vector with room for exactly `n` values, its memory advised.
pub fn try_with_capacity<T>(n: usize) -> Result<Vec<T>, TryReserveError> {
    let mut v: Vec<T> = Vec::new();
    v.try_reserve_exact(n)?;
    advise(
        v.as_mut_ptr().cast(),
        v.capacity() * std::mem::size_of::<T>(),
    );
    Ok(v)
}

/// `n` zero values, their memory advised before it is first written. The pages of a
/// large allocation come from the kernel already zero, so nothing is written here.
pub fn try_zeroed<T: bytemuck::Zeroable>(n: usize) -> Result<Vec<T>, TryReserveError> {
    // The reservation is the fallible probe: bytemuck's zeroed allocation reports
    // no reason, and `Vec`'s does.
    Vec::<T>::new().try_reserve_exact(n)?;
    let mut v = bytemuck::zeroed_vec::<T>(n);
    advise(v.as_mut_ptr().cast(), n * std::mem::size_of::<T>());
    Ok(v)
}

/// Ask for huge pages over the whole pages inside `[start, start + len)`.
fn advise(start: *mut u8, len: usize) {
    #[cfg(target_os = "linux")]
    if len >= ADVISED_FROM {
        const PAGE: usize = 4096;
        let first = (start as usize).next_multiple_of(PAGE);
        let end = (start as usize + len) / PAGE * PAGE;
        if end > first {
            // SAFETY: the range lies inside an allocation this process owns; the
            // advice changes how its pages are backed, never their contents.
            #[allow(unsafe_code)]
            unsafe {
                libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (start, len);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_buffers_are_zero_and_of_their_size() {
        for n in [0, 1, 1000, ADVISED_FROM / 8 + 3] {
            let v = try_zeroed::<u64>(n).expect("a small buffer fits");
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|&x| x == 0));
        }
    }

    #[test]
    fn capacity_is_reserved_and_a_size_past_memory_is_an_error() {
        let v = try_with_capacity::<u32>(ADVISED_FROM).expect("16 MiB fits");
        assert!(v.is_empty() && v.capacity() == ADVISED_FROM);
        assert!(try_with_capacity::<u64>(usize::MAX / 4).is_err());
        assert!(try_zeroed::<u64>(usize::MAX / 4).is_err());
    }
}
