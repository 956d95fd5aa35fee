//! The process's peak resident memory over a stretch of work (Linux `/proc`).
//!
//! [`PeakRss::start`] first hands the pages the allocator keeps from freed
//! blocks back to the kernel (glibc `malloc_trim`), so that work measured after
//! other work in the same process still shows its own rise, then resets the
//! kernel's peak mark (`/proc/self/clear_refs`) to the current RSS.

/// A started measurement: the RSS at its start.
pub struct PeakRss {
    base_kib: f64,
}

impl PeakRss {
    /// Starts a measurement; `None` where the kernel does not offer it.
    pub fn start() -> Option<PeakRss> {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        // SAFETY: malloc_trim only releases free pages of the allocator's own arenas.
        unsafe {
            libc::malloc_trim(0);
        }
        std::fs::write("/proc/self/clear_refs", "5").ok()?;
        Some(PeakRss {
            base_kib: status_kib("VmRSS:")?,
        })
    }

    /// Bytes by which the peak RSS rose above the start, so far.
    pub fn rise_bytes(&self) -> Option<f64> {
        let peak = status_kib("VmHWM:")?;
        Some((peak - self.base_kib).max(0.0) * 1024.0)
    }
}

fn status_kib(key: &str) -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_touched_block_raises_the_peak_by_its_size() {
        let Some(m) = PeakRss::start() else {
            eprintln!("skipped: /proc/self/clear_refs is not writable here");
            return;
        };
        let size = 64 << 20;
        let mut block = vec![0u8; size];
        // Touch every page so that it is resident.
        for i in (0..size).step_by(4096) {
            block[i] = 1;
        }
        std::hint::black_box(&block);
        let rise = m.rise_bytes().expect("VmHWM readable");
        drop(block);
        // At least the block (less a page of rounding); at most twice it (the
        // test harness's other threads may allocate meanwhile).
        assert!(
            rise >= (size - 4096) as f64 && rise <= 2.0 * size as f64,
            "rise {rise} for a block of {size} bytes"
        );
    }
}
