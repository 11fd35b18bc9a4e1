//! The ranks a training runs on: one process ([`ppo::Single`]), or an MPI job
//! (`mpirun -n N trainer run.toml`, `srun` under Slurm) in a build with `--features mpi`.
//!
//! MPI is used only when the process was started by an MPI launcher (its environment says
//! so), so an MPI build started by hand trains as one process, exactly as a build without
//! MPI does. A build without MPI started as one of several ranks refuses to start (the
//! ranks would each train the whole run and write the same folder).
//!
//! Faults: an error on any rank prints `trainer: rank R of N: error: ...` and aborts the
//! whole job (`MPI_Abort`), and so does a panic; a rank that is killed is reported by the
//! launcher, which ends the others. No rank waits for one that is gone.

use anyhow::Result;
use ppo::Collective;

/// Where the launcher says how many ranks the job has: OpenMPI's mpirun, MPICH/Hydra and
/// other PMI launchers, and Slurm's srun (a job step's tasks; the batch script itself is
/// not a step). Only OpenMPI's mpirun was tried here (no Slurm on the development machine).
const SIZE_VARS: [&str; 3] = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"];

/// The number of ranks the launcher started, when this process was started by one.
fn launched_ranks() -> Option<usize> {
    SIZE_VARS
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse::<usize>().ok())
}

/// The processes of this training: MPI's world when an MPI launcher started this process
/// (and the build has MPI), else one process.
pub fn init() -> Result<Box<dyn Collective>> {
    match launched_ranks() {
        Some(n) if n > 1 => start_mpi(n),
        _ => Ok(Box::new(ppo::Single)),
    }
}

#[cfg(not(feature = "mpi"))]
fn start_mpi(n: usize) -> Result<Box<dyn Collective>> {
    anyhow::bail!(
        "started by an MPI launcher as one of {n} ranks, but this trainer was built without \
         MPI; build it with `cargo build --release -p trainer --features mpi` (see docs/USAGE.md, \
         \"Training on a cluster\")"
    )
}

#[cfg(feature = "mpi")]
fn start_mpi(_n: usize) -> Result<Box<dyn Collective>> {
    Ok(Box::new(mpi_world::MpiWorld::init()?))
}

/// Ends the whole job after an error on this rank (a no-op for one process): prints the
/// rank and the error, then aborts every rank.
pub fn abort_on_error(comm: &dyn Collective, err: &anyhow::Error) {
    if comm.size() > 1 {
        say(&format!(
            "trainer: rank {} of {}: error: {err:#}\n",
            comm.rank(),
            comm.size()
        ));
        #[cfg(feature = "mpi")]
        mpi_world::abort_job();
    }
}

/// Rank `comm.rank()`'s share of `total` items (environments, test episodes): the first
/// index and the count, the remainder going one each to the first ranks.
pub fn share(total: usize, comm: &dyn Collective) -> (usize, usize) {
    split(total, comm.rank(), comm.size())
}

fn split(total: usize, rank: usize, size: usize) -> (usize, usize) {
    let size = size.max(1);
    let (base, extra) = (total / size, total % size);
    (
        rank * base + rank.min(extra),
        base + usize::from(rank < extra),
    )
}

/// Fails on every rank unless every rank's configuration has the hash rank 0's has (ranks
/// started with different run.toml files or `--set`s would not train one run).
pub fn check_same_config(comm: &dyn Collective, hash: &str) -> Result<()> {
    let mine = ppo::Fnv1a::of(hash.as_bytes());
    let all = comm.gather_u64(mine);
    let differ: Vec<usize> = (0..all.len()).filter(|&r| all[r] != all[0]).collect();
    anyhow::ensure!(
        differ.is_empty(),
        "the ranks disagree on the configuration: rank(s) {differ:?} differ from rank 0 \
         (this rank's config hash {hash}); start every rank with the same run.toml and --set"
    );
    Ok(())
}

/// Fails on every rank unless every rank's training state has rank 0's checksum.
pub fn check_same_state(comm: &dyn Collective, checksum: u64, iteration: u64) -> Result<()> {
    let all = comm.gather_u64(checksum);
    let differ: Vec<usize> = (0..all.len()).filter(|&r| all[r] != all[0]).collect();
    anyhow::ensure!(
        differ.is_empty(),
        "the ranks' training states differ at iteration {iteration}: rank(s) {differ:?} have \
         another checksum than rank 0 (checksums {all:016x?}); the run stops, as its ranks \
         no longer train one policy"
    );
    Ok(())
}

/// Writes `message` to stderr in one write, so that the launcher's own messages about the
/// abort that follows cannot cut it in two.
fn say(message: &str) {
    use std::io::Write as _;
    let _ = std::io::stderr().write_all(message.as_bytes());
}

/// The threads a rank's environments get when `[train] threads` is 0: the cores this
/// process may run on, shared among the ranks on its machine.
pub fn default_threads(local_ranks: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (cores / local_ranks.max(1)).max(1)
}

#[cfg(feature = "mpi")]
mod mpi_world {
    use std::cell::Cell;
    use std::time::Instant;

    use anyhow::Result;
    use mpi::collective::SystemOperation;
    use mpi::topology::{Communicator as _, SimpleCommunicator};
    use mpi::traits::*;

    /// MPI's world communicator, with the time and bytes its collectives took since
    /// [`ppo::Collective::take_traffic`].
    pub struct MpiWorld {
        _universe: mpi::environment::Universe,
        world: SimpleCommunicator,
        local_ranks: usize,
        secs: Cell<f64>,
        bytes: Cell<u64>,
    }

    /// Aborts every rank of the job (MPI_Abort on the world).
    pub fn abort_job() {
        SimpleCommunicator::world().abort(1);
    }

    impl MpiWorld {
        /// Initialises MPI; a panic on any rank from here on aborts the job.
        pub fn init() -> Result<Self> {
            let universe = mpi::initialize()
                .ok_or_else(|| anyhow::anyhow!("MPI was already initialised in this process"))?;
            let world = universe.world();
            let local_ranks = world.split_shared(world.rank()).size() as usize;
            let (rank, size) = (world.rank(), world.size());
            let default_hook = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                super::say(&format!(
                    "trainer: rank {rank} of {size} panicked: {info}\n"
                ));
                default_hook(info);
                abort_job();
            }));
            Ok(Self {
                _universe: universe,
                world,
                local_ranks,
                secs: Cell::new(0.0),
                bytes: Cell::new(0),
            })
        }

        fn timed<T>(&self, bytes: usize, f: impl FnOnce() -> T) -> T {
            let t0 = Instant::now();
            let out = f();
            self.secs.set(self.secs.get() + t0.elapsed().as_secs_f64());
            self.bytes.set(self.bytes.get() + bytes as u64);
            out
        }

        fn reduce<T: Equivalence + Copy + Default>(&self, buf: &mut [T], op: SystemOperation) {
            let send = buf.to_vec();
            self.timed(std::mem::size_of_val(buf), || {
                self.world.all_reduce_into(&send[..], buf, op);
            });
        }
    }

    impl ppo::Collective for MpiWorld {
        fn rank(&self) -> usize {
            self.world.rank() as usize
        }
        fn size(&self) -> usize {
            self.world.size() as usize
        }
        fn local_ranks(&self) -> usize {
            self.local_ranks
        }
        fn sum_f32(&self, buf: &mut [f32]) {
            self.reduce(buf, SystemOperation::sum());
        }
        fn sum_f64(&self, buf: &mut [f64]) {
            self.reduce(buf, SystemOperation::sum());
        }
        fn max_f64(&self, buf: &mut [f64]) {
            self.reduce(buf, SystemOperation::max());
        }
        fn broadcast_f32(&self, buf: &mut [f32]) {
            self.timed(std::mem::size_of_val(buf), || {
                self.world.process_at_rank(0).broadcast_into(buf);
            });
        }
        fn broadcast_bytes(&self, buf: &mut Vec<u8>) {
            let mut len = [buf.len() as u64];
            self.timed(8, || {
                self.world.process_at_rank(0).broadcast_into(&mut len[..])
            });
            buf.resize(len[0] as usize, 0);
            self.timed(buf.len(), || {
                self.world.process_at_rank(0).broadcast_into(&mut buf[..]);
            });
        }
        fn gather_u64(&self, value: u64) -> Vec<u64> {
            let mut out = vec![0u64; self.size()];
            self.timed(8, || self.world.all_gather_into(&value, &mut out[..]));
            out
        }
        fn take_traffic(&self) -> (f64, u64) {
            (self.secs.replace(0.0), self.bytes.replace(0))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::split;

    #[test]
    fn shares_cover_the_items_once_in_rank_order() {
        // By hand: 16 over 2 ranks is 8 + 8; 10 over 4 is 3, 3, 2, 2 (the remainder 2 to
        // ranks 0 and 1); 3 over 4 leaves rank 3 with none.
        assert_eq!([split(16, 0, 2), split(16, 1, 2)], [(0, 8), (8, 8)]);
        let tens: Vec<_> = (0..4).map(|r| split(10, r, 4)).collect();
        assert_eq!(tens, [(0, 3), (3, 3), (6, 2), (8, 2)]);
        assert_eq!(split(3, 3, 4), (3, 0));
        assert_eq!(split(7, 0, 1), (0, 7));
    }
}
