//! The rubberdem command line: a thin layer over the library.

mod cli;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "rubberdem",
    version,
    about = "Bonded-particle DEM of rubber-like specimens (regular sphere packings with contact bonds), with exact lattice theory"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Uniaxial test of an experiment file (TOML; every field defaults to the
    /// paper's 10 mm BCC cube, Table 1, 1 % tension). Prints E and ν of the
    /// finite specimen beside the infinite lattice's exact values.
    Run(cli::run::Args),

    /// Time and peak memory of E and ν of BCC cubes at 1 % strain (the
    /// paper's cube is 14 cells); each size runs in its own child process.
    Bench(cli::bench::Args),

    /// Run the validation suite on a registered bond law (balance,
    /// objectivity, energy, tangent, patch test, two-particle dynamics,
    /// static vs explicit, peers). Exits 1 if any check fails.
    ValidateLaw(cli::validate_law::Args),

    /// Run the experiment's gripped test (clamped) in rubberdem, LAMMPS
    /// (bpm/rotational) and YADE (CohFrictMat), measure all three with
    /// rubberdem's definitions and print the table. Exits 1 on disagreement.
    Crosscheck(cli::crosscheck::Args),

    /// Write the LAMMPS input and the YADE script of an experiment's gripped
    /// test (the committed ones: `rubberdem generate examples/paper_bcc.toml`).
    Generate(cli::generate::Args),

    /// Reproduce the paper's whole study (Figs. 2-11, Table 2) and write the
    /// code-verification report: index.html (self-contained), report.md,
    /// report.json and the SVG plots. Exits 1 if a verification check fails.
    Report(cli::report::Args),

    /// Diagnose measured data (CSV: strain, stress_pa [, lateral_strain,
    /// strain_rate_per_s, test]): fit the paper's model, analyse what it
    /// misses, fit each bond-law extension and name the cause with the
    /// largest held-out gain (or none).
    Diagnose(cli::diagnose::Args),

    /// Calibrate a volumetric bond law to a target E and ν on the periodic
    /// cell (isotropic: the same ν along [100], [110] and [111]) and print
    /// the law's parameters, ready for an experiment file's [law] section.
    Calibrate(cli::calibrate::Args),

    /// Elastic constants of the infinite (periodic) lattice.
    Periodic(cli::periodic::Args),
}

fn execute(cli: Cli) -> rubberdem::Result<()> {
    match cli.command {
        Command::Run(a) => cli::run::execute(a),
        Command::Bench(a) => cli::bench::execute(a),
        Command::ValidateLaw(a) => cli::validate_law::execute(a),
        Command::Crosscheck(a) => cli::crosscheck::execute(a),
        Command::Generate(a) => cli::generate::execute(a),
        Command::Report(a) => cli::report::execute(a),
        Command::Diagnose(a) => cli::diagnose::execute(a),
        Command::Calibrate(a) => cli::calibrate::execute(a),
        Command::Periodic(a) => cli::periodic::execute(a),
    }
}

/// glibc's malloc keeps up to 64 MiB of freed memory for reuse instead of
/// handing it back to the kernel at once, and maps only blocks larger than
/// that by themselves (its defaults: 128 KiB, rising with what is freed,
/// to 32 MiB at most). A static solve builds and drops block matrices of
/// megabytes many times over (tangents, A·P, prolongations); without this
/// each block handed back is mapped and zeroed by the kernel again, page
/// by page, when the next one is made. The peak memory of big runs does
/// not change: their arrays are far larger than the threshold
/// (BENCHMARKS.md, "Process settings"). Best effort: another C library
/// keeps its own defaults.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        const BYTES: libc::c_int = 64 << 20;
        // SAFETY: mallopt only sets two of malloc's parameters, here before
        // any other thread is started.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, BYTES);
            libc::mallopt(libc::M_TRIM_THRESHOLD, BYTES);
        }
    }
}

/// Blocks of 4–16 MiB (vectors and block matrices of specimens up to tens
/// of thousands of spheres, the coarse levels' of bigger ones) are aligned
/// to 2 MiB and advised for transparent huge pages (`MADV_HUGEPAGE`; this
/// machine's kernel backs only advised memory with them). A static solve
/// writes most of its memory for the first time once, page by page; a
/// huge page is faulted in at once instead of as 512 small ones. glibc's own `glibc.malloc.hugetlb=1`
/// does as much, but glibc reads it only from the environment. The range
/// has an upper end because advising larger blocks too made the biggest
/// runs slower and raised their peak (BENCHMARKS.md, "Process settings"). The
/// bits of every result are the same: only the pages change.
#[cfg(target_os = "linux")]
struct HugePageAdvice;

#[cfg(target_os = "linux")]
impl HugePageAdvice {
    const PAGE: usize = 2 << 20;
    const SIZES: std::ops::RangeInclusive<usize> = (4 << 20)..=(16 << 20);

    /// The layout a block of `layout` is allocated with: 2 MiB-aligned in
    /// the advised range, as asked otherwise (a function of the size only,
    /// so that dealloc and realloc see the same one).
    fn aligned(layout: std::alloc::Layout) -> std::alloc::Layout {
        if Self::SIZES.contains(&layout.size()) {
            layout
                .align_to(Self::PAGE)
                .expect("a power of two below the size")
        } else {
            layout
        }
    }
}

// SAFETY: every block comes from the system allocator with the layout
// `aligned` gives and is returned to it with the same one; madvise only
// changes how the kernel backs the block's whole 2 MiB pages, never its
// contents or extent.
#[cfg(target_os = "linux")]
unsafe impl std::alloc::GlobalAlloc for HugePageAdvice {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let aligned = Self::aligned(layout);
        // SAFETY: a non-zero size (the range's, or the caller's).
        let block = unsafe { std::alloc::System.alloc(aligned) };
        if aligned != layout && !block.is_null() {
            // SAFETY: the block's own whole pages; a refusal is harmless.
            unsafe {
                libc::madvise(
                    block.cast(),
                    layout.size() & !(Self::PAGE - 1),
                    libc::MADV_HUGEPAGE,
                );
            }
        }
        block
    }

    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        if Self::aligned(layout) == layout {
            // SAFETY: as `alloc`. The system's own (calloc), which does not
            // clear memory the kernel has just mapped, already zero: a
            // large `vec![0.0; n]` is then touched only where it is written.
            return unsafe { std::alloc::System.alloc_zeroed(layout) };
        }
        // SAFETY: a block from `alloc` (advised before it is touched),
        // cleared in full.
        unsafe {
            let block = self.alloc(layout);
            if !block.is_null() {
                std::ptr::write_bytes(block, 0, layout.size());
            }
            block
        }
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: allocated by `alloc` with this very layout.
        unsafe { std::alloc::System.dealloc(block, Self::aligned(layout)) }
    }

    unsafe fn realloc(
        &self,
        block: *mut u8,
        layout: std::alloc::Layout,
        new_size: usize,
    ) -> *mut u8 {
        // SAFETY: the caller's guarantees (a valid layout for the new size).
        let new_layout =
            unsafe { std::alloc::Layout::from_size_align_unchecked(new_size, layout.align()) };
        if Self::aligned(layout) == layout && Self::aligned(new_layout) == new_layout {
            // SAFETY: as `dealloc`; neither size is advised.
            return unsafe { std::alloc::System.realloc(block, layout, new_size) };
        }
        // SAFETY: a fresh block, the old one's bytes copied, then freed.
        unsafe {
            let moved = self.alloc(new_layout);
            if !moved.is_null() {
                std::ptr::copy_nonoverlapping(block, moved, layout.size().min(new_size));
                self.dealloc(block, layout);
            }
            moved
        }
    }
}

#[cfg(target_os = "linux")]
#[global_allocator]
static ALLOCATOR: HugePageAdvice = HugePageAdvice;

fn main() {
    keep_freed_memory();
    // An interrupt removes every staged output before the process ends:
    // nothing half-written, no temporary file left behind.
    // The exit code is the shell's for a process ended by that signal,
    // 128 + its number (SIGINT 130, SIGTERM 143, SIGHUP 129).
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                rubberdem::io::outputs::remove_pending();
                eprintln!("interrupted: no output written");
                std::process::exit(128 + signal);
            }
        });
    }
    // The main thread joins the global pool as its worker 0, so that each
    // of the static solver's thousands of short parallel loops starts on a
    // worker that takes part in it instead of being injected into the pool
    // and waited for. Running the whole command on a pool worker
    // (`rayon::scope`) is as fast but moves the command's allocations into
    // a worker's malloc arena, which raised the peak memory of the biggest
    // runs (BENCHMARKS.md, "Process settings"). An error here means a pool
    // already exists.
    let _ = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global();
    let cli = Cli::parse();
    if let Err(e) = execute(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::HugePageAdvice;

    /// A vector grown from below the advised range through it and past it
    /// (every reallocation case: system to advised, advised to advised,
    /// advised to system) keeps every byte written, and each advised block
    /// is 2 MiB-aligned.
    #[test]
    fn growth_through_the_advised_range_keeps_every_byte() {
        let mut v: Vec<u32> = Vec::with_capacity(1 << 18);
        for k in 0..(24u32 << 18) {
            v.push(k.wrapping_mul(2_654_435_761));
            let bytes = v.capacity() * 4;
            if HugePageAdvice::SIZES.contains(&bytes) {
                assert_eq!(v.as_ptr() as usize % HugePageAdvice::PAGE, 0);
            }
        }
        assert!(v.capacity() * 4 > *HugePageAdvice::SIZES.end());
        for (k, x) in v.iter().enumerate() {
            assert_eq!(*x, (k as u32).wrapping_mul(2_654_435_761));
        }
    }

    /// Zeroed blocks read zero in the range and out of it, also where a
    /// block of the same size was freed dirty just before.
    #[test]
    fn zeroed_blocks_are_zero_in_and_out_of_the_range() {
        for mib in [1usize, 4, 8, 16, 40] {
            let n = (mib << 20) / 8;
            drop(vec![f64::MAX; n]);
            let v = vec![0.0f64; n];
            assert!(v.iter().all(|&x| x.to_bits() == 0), "{mib} MiB");
        }
    }
}
