//! Which CPUs a lockstep worker's threads run on.
//!
//! A lockstep tick of the swarm path is a chain of hand-offs: the
//! simulator's thread to its participant's event loop, over loopback to
//! the controllers' event loop, to the controller host's thread, and back.
//! Each hand-off wakes a sleeping thread. Woken on another CPU, a thread
//! waits for an inter-processor interrupt and for that CPU to leave its
//! idle state; woken on the same CPU, it runs as soon as the waker sleeps.
//! So the threads of one worker (its two participants and its two node
//! threads) run on one CPU: 4.7x the lockstep ticks per second on the
//! machine of BENCHMARKS.md ("ROS 2 lockstep"). Several workers go to
//! different CPUs, starting from the one this thread runs on, so that two
//! runs started side by side do not share one.
//!
//! Only on Linux; elsewhere the threads run where the scheduler puts them.

/// The CPUs this thread may run on, ascending (empty where unknown).
pub fn allowed() -> Vec<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: a zeroed cpu_set_t is an empty set; sched_getaffinity
        // writes at most its size into it.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect()
    }
    #[cfg(not(target_os = "linux"))]
    {
        Vec::new()
    }
}

/// Lets this thread, and every thread it starts from now on, run on `cpus`
/// only. Returns whether that took effect.
pub fn restrict_to(cpus: &[usize]) -> bool {
    #[cfg(target_os = "linux")]
    {
        if cpus.is_empty() {
            return false;
        }
        // SAFETY: as in `allowed`; CPU_SET ignores CPUs past the set's size.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        for &c in cpus {
            unsafe { libc::CPU_SET(c, &mut set) };
        }
        unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = cpus;
        false
    }
}

/// The CPU this thread is running on now, if the OS says.
fn current() -> Option<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: sched_getcpu takes no arguments and has no preconditions.
        let c = unsafe { libc::sched_getcpu() };
        usize::try_from(c).ok()
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// The CPU of worker `k` of `workers` among `allowed`: one CPU each,
/// round-robin from `start`'s place in the set. `None` when there is no
/// choice to make (one CPU allowed, or none known).
pub fn cpu_of_worker(k: usize, allowed: &[usize], start: Option<usize>) -> Option<usize> {
    if allowed.len() < 2 {
        return None;
    }
    let first = start.and_then(|c| allowed.iter().position(|&a| a == c)).unwrap_or(0);
    Some(allowed[(first + k) % allowed.len()])
}

/// While alive, this thread (and what it starts) runs on worker `k`'s CPU;
/// dropped, it may run anywhere it could before.
pub struct PinnedForWorker {
    before: Vec<usize>,
}

impl PinnedForWorker {
    /// Restricts this thread to worker `k`'s CPU (see [`cpu_of_worker`]);
    /// `None` when nothing was changed.
    pub fn new(k: usize, start: Option<usize>) -> Option<PinnedForWorker> {
        let before = allowed();
        let cpu = cpu_of_worker(k, &before, start)?;
        restrict_to(&[cpu]).then_some(PinnedForWorker { before })
    }

    /// Where the first worker's CPU is counted from: the CPU this thread is on now.
    pub fn start() -> Option<usize> {
        current()
    }
}

impl Drop for PinnedForWorker {
    fn drop(&mut self) {
        restrict_to(&self.before);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn workers_take_one_cpu_each_round_robin_from_the_current_one() {
        let allowed = [0, 2, 3, 5];
        let of = |k, start| cpu_of_worker(k, &allowed, start);
        assert_eq!((0..5).map(|k| of(k, Some(3)).unwrap()).collect::<Vec<_>>(), [3, 5, 0, 2, 3]);
        assert_eq!(of(1, None), Some(2), "an unknown current CPU counts from the first");
        assert_eq!(of(0, Some(7)), Some(0), "a current CPU outside the set counts from the first");
        assert_eq!(cpu_of_worker(0, &[4], Some(4)), None, "one CPU: nothing to choose");
        assert_eq!(cpu_of_worker(0, &[], None), None);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_pinned_thread_and_the_threads_it_starts_run_on_one_cpu_until_the_guard_drops() {
        std::thread::spawn(|| {
            let before = allowed();
            assert!(!before.is_empty(), "sched_getaffinity answers on Linux");
            let Some(pinned) = PinnedForWorker::new(0, PinnedForWorker::start()) else {
                if before.len() > 1 {
                    // Several CPUs, yet this process may not change its
                    // affinity (a container's policy): the graph then runs
                    // unpinned, and there is nothing here to check.
                    let what = "sched_setaffinity is refused here: the pinning cannot be checked";
                    let strict = std::env::var_os("KILOBOTS_NO_SKIP").is_some_and(|v| !v.is_empty() && v != "0");
                    assert!(!strict, "{what}; KILOBOTS_NO_SKIP is set, so this is a failure, not a skip");
                    eprintln!("skipped: a_pinned_thread_and_the_threads_it_starts_run_on_one_cpu_until_the_guard_drops: {what}");
                }
                return;
            };
            let here = allowed();
            assert_eq!(here.len(), 1);
            let child = std::thread::spawn(allowed).join().unwrap();
            assert_eq!(child, here, "a thread started while pinned inherits the CPU");
            drop(pinned);
            assert_eq!(allowed(), before);
        })
        .join()
        .unwrap();
    }
}
