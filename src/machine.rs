//! Facts about the machine a run is on, read where it starts (bottom
//! layer: anything may use it).

/// The memory available to a new process \[bytes\]: `MemAvailable` of
/// /proc/meminfo (None where there is no such file: no check is made).
pub fn available_memory_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Below this a run is not checked against the available memory (any
/// machine that runs rubberdem has it), which spares small runs the
/// look-up: 256 MiB.
pub const CHECK_ABOVE_BYTES: f64 = 256.0 * 1024.0 * 1024.0;

/// Bytes as GiB with two decimals, for messages.
pub fn gib(bytes: f64) -> String {
    format!("{:.2} GiB", bytes / (1u64 << 30) as f64)
}
