//! A morph shared among cooperating processes (an MPI run's ranks). Every process
//! holds the whole mesh and motion and fits the same field (the fit is over the
//! sources, a small part of the work), then evaluates it at the points it owns
//! only; after each increment every process gets every point's new position. What
//! an evaluation decides across all points together, the Delaunay graph's
//! sub-steps (which of its elements hold points), is decided on flags every
//! process contributes to. So the result is a single process's, to the last bit:
//! each point's displacement is computed as there, every choice on the same data.
//!
//! A process may instead hold only its piece of the mesh ([`crate::pieces`]).
//!
//! The processes' transport is the caller's ([`Collective`]); this crate knows no
//! MPI.

/// What the processes of a shared morph do together.
pub trait Collective {
    /// Every process's `flags` or-ed together, in place (each process passes its
    /// own, all of the same length).
    fn any(&self, flags: &mut [bool]);

    /// Every process's `mine`, in the processes' order (this one's among them).
    fn all_gather(&self, mine: &[u8]) -> Vec<Vec<u8>>;
}

/// How processes that each hold the whole mesh share its points' new positions.
pub trait Gather {
    /// Every point's position from the process that owns it: this process's
    /// own points' values (in the order of [`Shared::own`]) given, `all` (one per
    /// point of the mesh) filled.
    fn gather(&self, own: &[[f64; 3]], all: &mut [[f64; 3]]);
}

/// How a process shares a morph: it holds the whole mesh and evaluates its own
/// points ([`Shared`]), or it holds only its piece ([`crate::pieces::Piece`]).
#[derive(Clone, Copy)]
pub enum Among<'a> {
    Owned(Shared<'a>),
    Piece(crate::pieces::Piece<'a>),
}

impl<'a> Among<'a> {
    pub fn collective(&self) -> &'a dyn Collective {
        match self {
            Among::Owned(s) => s.collective,
            Among::Piece(p) => p.collective,
        }
    }
}

/// This process's share of a morph.
#[derive(Clone, Copy)]
pub struct Shared<'a> {
    /// The points this process evaluates, ascending; each point is one process's.
    pub own: &'a [usize],
    pub collective: &'a dyn Collective,
    pub gather: &'a dyn Gather,
}

#[cfg(test)]
pub(crate) mod testutil {
    use std::sync::{Barrier, Mutex};

    use super::*;

    /// The methods that share a morph among processes, as `Choice::new` takes
    /// them: a name and one option.
    pub(crate) const SHARED_METHODS: [(&str, Option<(&str, &str)>); 5] = [
        ("rbf", None),
        ("rbf", Some(("greedy", "1e-4"))),
        ("idw", None),
        ("delaunay-graph", None),
        ("rbf-msa", None),
    ];

    /// The options of one of [`SHARED_METHODS`].
    pub(crate) fn options_of(option: Option<(&str, &str)>) -> crate::MethodOptions {
        let mut options = crate::MethodOptions::default();
        if let Some((key, value)) = option {
            options.set(key, value).expect("option");
        }
        options
    }

    /// Processes as threads: flags and points met in shared buffers between
    /// barriers.
    pub(crate) struct Threads {
        pub barrier: Barrier,
        pub flags: Mutex<Vec<bool>>,
        pub points: Mutex<Vec<[f64; 3]>>,
        pub bytes: Mutex<Vec<Vec<u8>>>,
        pub owners: Vec<Vec<usize>>,
    }

    /// One thread's side, knowing its own points.
    pub(crate) struct Member<'a> {
        pub all: &'a Threads,
        pub rank: usize,
    }

    impl Collective for Member<'_> {
        fn any(&self, flags: &mut [bool]) {
            {
                let mut f = self.all.flags.lock().expect("flags");
                if f.len() != flags.len() {
                    *f = vec![false; flags.len()];
                }
                for (a, b) in f.iter_mut().zip(flags.iter()) {
                    *a |= *b;
                }
            }
            self.all.barrier.wait();
            flags.copy_from_slice(&self.all.flags.lock().expect("flags"));
            if self.all.barrier.wait().is_leader() {
                self.all.flags.lock().expect("flags").clear();
            }
            self.all.barrier.wait();
        }

        fn all_gather(&self, mine: &[u8]) -> Vec<Vec<u8>> {
            {
                let mut b = self.all.bytes.lock().expect("bytes");
                if b.is_empty() {
                    *b = vec![Vec::new(); self.all.owners.len()];
                }
                b[self.rank] = mine.to_vec();
            }
            self.all.barrier.wait();
            let out = self.all.bytes.lock().expect("bytes").clone();
            if self.all.barrier.wait().is_leader() {
                self.all.bytes.lock().expect("bytes").clear();
            }
            self.all.barrier.wait();
            out
        }
    }

    impl Gather for Member<'_> {
        fn gather(&self, own: &[[f64; 3]], all: &mut [[f64; 3]]) {
            {
                let mut p = self.all.points.lock().expect("points");
                if p.len() != all.len() {
                    *p = vec![[0.0; 3]; all.len()];
                }
                for (&i, v) in self.all.owners[self.rank].iter().zip(own) {
                    p[i] = *v;
                }
            }
            self.all.barrier.wait();
            all.copy_from_slice(&self.all.points.lock().expect("points"));
            if self.all.barrier.wait().is_leader() {
                self.all.points.lock().expect("points").clear();
            }
            self.all.barrier.wait();
        }
    }

    impl Threads {
        /// For `k` processes, `owners` giving each one's points (when they share
        /// the whole mesh).
        pub(crate) fn new(k: usize, owners: Vec<Vec<usize>>) -> Threads {
            assert_eq!(owners.len(), k);
            Threads {
                barrier: Barrier::new(k),
                flags: Mutex::new(Vec::new()),
                points: Mutex::new(Vec::new()),
                bytes: Mutex::new(Vec::new()),
                owners,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testutil::{Member, Threads};
    use super::*;
    use crate::choose::Choice;
    use crate::{BoundaryMotion, Motion};

    /// A 21 x 21 lattice in the unit square, its edge fixed and a block at its
    /// centre turned 40 degrees in three increments.
    fn case() -> (Vec<[f64; 3]>, BoundaryMotion) {
        let n = 21;
        let points: Vec<[f64; 3]> = (0..n * n)
            .map(|k| [(k % n) as f64 / 20.0, (k / n) as f64 / 20.0, 0.0])
            .collect();
        let mut prescribed = Vec::new();
        for (i, p) in points.iter().enumerate() {
            let edge = p[0] == 0.0 || p[1] == 0.0 || p[0] == 1.0 || p[1] == 1.0;
            let block = (p[0] - 0.5).abs() < 0.11 && (p[1] - 0.5).abs() < 0.11;
            if edge {
                prescribed.push((i, Motion::Fixed));
            } else if block {
                prescribed.push((
                    i,
                    Motion::Rigid {
                        axis: [0.0, 0.0, 1.0],
                        origin: [0.5, 0.5, 0.0],
                        degrees: 40.0,
                        translate: [0.02, 0.0, 0.0],
                    },
                ));
            }
        }
        let motion = BoundaryMotion {
            prescribed,
            steps: 3,
            ..BoundaryMotion::default()
        };
        (points, motion)
    }

    /// Three threads sharing a morph end where one process does, to 1e-12, for
    /// each meshless method (the Delaunay graph's sub-steps chosen together).
    #[test]
    fn a_shared_morph_is_the_single_process_morph() {
        let (points, motion) = case();
        let k = 3;
        for (name, option) in testutil::SHARED_METHODS {
            let options = testutil::options_of(option);
            let Ok(Choice::Meshless(method)) = Choice::new(name, &options, 2) else {
                panic!("{name} is meshless");
            };
            let (serial, _) = crate::morph(&points, &motion, &method, &|_| {}).expect("serial");
            // Owners interleaved, so that no process's points are one region.
            let owners: Vec<Vec<usize>> = (0..k)
                .map(|r| (0..points.len()).filter(|i| i % k == r).collect())
                .collect();
            let threads = Threads::new(k, owners);
            let results: Vec<Vec<[f64; 3]>> = std::thread::scope(|s| {
                let handles: Vec<_> = (0..k)
                    .map(|rank| {
                        let (threads, points, motion, method) =
                            (&threads, &points, &motion, &method);
                        s.spawn(move || {
                            let member = Member { all: threads, rank };
                            let share = Shared {
                                own: &threads.owners[rank],
                                collective: &member,
                                gather: &member,
                            };
                            crate::morph_among(points, motion, method, &|_| {}, Among::Owned(share))
                                .expect("shared")
                                .0
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("thread"))
                    .collect()
            });
            for (rank, moved) in results.iter().enumerate() {
                // Bit for bit but where a point lies on a face the graph's elements
                // share: located in either, its interpolation rounds differently.
                let worst = moved
                    .iter()
                    .zip(&serial)
                    .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
                    .fold(0.0, f64::max);
                assert!(
                    worst <= 1e-12,
                    "{name} {option:?}: rank {rank} differs by {worst:e}"
                );
            }
            assert!(serial != points, "{name}: it moved");
        }
    }
}
