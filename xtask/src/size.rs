//! `cargo xtask size`: the firmware image's flash and RAM against their budgets.
//!
//! Flash and static RAM come from the ELF's allocated sections. The stack high-water mark is
//! measured: the image paints its whole stack region with `0xCCCC_CCCC` at reset
//! (cortex-m-rt's `paint-stack`), a rescue episode runs on it under QEMU exactly as
//! `host-sim --link qemu` runs one (the same world, the same frames, every state digest
//! checked against an in-process twin), and then QEMU's monitor saves the stack region of
//! guest memory to a file: the words from the bottom of the region up to the first one that
//! is no longer paint were never written. See docs/decisions/0006-firmware-size.md.

use std::io::{BufReader, Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use brain_core::{Brain, BrainConfig, Fixed, Scalar, SensorFrame};
use hil_protocol::{
    CoreMsg, DELIMITER, FrameDecoder, HostMsg, MAX_FRAME, PROTOCOL_VERSION, Preset, QueryKind,
    SCHEMA, check_hello_ack, encode,
};
use host_sim::link::QemuMachine;
use host_sim::scenario::Scenario;
use host_sim::world::World;

use crate::elf::Elf;

/// Flash budget of the rescue image: text, rodata and the initial values of data.
pub const FLASH_BUDGET: u32 = 32 * 1024;
/// RAM budget of the rescue image: data, bss and the stack high-water mark.
pub const RAM_BUDGET: u32 = 8 * 1024;

/// What cortex-m-rt's `paint-stack` fills the stack region with (`STACK_PAINT_VALUE`).
const PAINT: u32 = 0xCCCC_CCCC;
/// The start of the SRAM region in the ARMv7-M memory map: sections at or above it are RAM.
const SRAM_START: u32 = 0x2000_0000;
/// How long one answer of the firmware may take.
const ANSWER_TIMEOUT: Duration = Duration::from_secs(20);

/// Flash and static RAM of an image, from its sections.
pub struct StaticSize {
    /// Bytes in flash: every allocated section with contents (`.data` included, whose initial
    /// values flash holds).
    pub flash: u32,
    /// Bytes of RAM taken before the stack: `.data`, `.bss`, `.uninit`.
    pub static_ram: u32,
    /// `(name, size)` of every non-empty allocated section.
    pub sections: Vec<(String, u32)>,
    /// The stack region `[_stack_end, _stack_start)`.
    pub stack_region: (u32, u32),
    /// Symbols of `core::fmt` (its formatting machinery; should be none).
    pub fmt_symbols: usize,
    /// Floating-point routines: soft float for `f64` and `f32` (`__aeabi_d*`, `__aeabi_f*`,
    /// `__*df3`, `__*sf3`, the conversions) and libm (should be none: the presets' derived
    /// values are computed at compile time, `brain_core::PreparedConfig`).
    pub soft_float_symbols: Vec<String>,
}

/// Reads the sizes of the image at `path`.
pub fn static_size(path: &Path) -> Result<StaticSize, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let elf = Elf::parse(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut flash = 0;
    let mut static_ram = 0;
    let mut sections = Vec::new();
    for s in elf.sections.iter().filter(|s| s.size > 0) {
        if s.has_contents {
            flash += s.size;
        }
        if s.addr >= SRAM_START {
            static_ram += s.size;
        }
        sections.push((s.name.clone(), s.size));
    }
    let symbol = |name: &str| {
        elf.symbol(name).ok_or_else(|| {
            format!(
                "{}: no symbol {name} (is cortex-m-rt's paint-stack on?)",
                path.display()
            )
        })
    };
    let stack_region = (symbol("_stack_end")?, symbol("_stack_start")?);
    if stack_region.0 >= stack_region.1 {
        return Err(format!("empty stack region {stack_region:x?}"));
    }
    // Legacy mangling: `_ZN4core3fmt...` (`core::panicking::panic_fmt` is not the machinery).
    let fmt_symbols = elf
        .symbols
        .iter()
        .filter(|s| s.name.contains("4core3fmt"))
        .count();
    let mut soft_float_symbols: Vec<String> = elf
        .symbols
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| is_floating_point(n))
        .map(str::to_string)
        .collect();
    soft_float_symbols.sort();
    soft_float_symbols.dedup();
    Ok(StaticSize {
        flash,
        static_ram,
        sections,
        stack_region,
        fmt_symbols,
        soft_float_symbols,
    })
}

/// The stack measurement of one episode.
pub struct StackUse {
    /// Bytes of the stack region ever written.
    pub high_water: u32,
    /// Robot steps the episode ran.
    pub robot_steps: u32,
    /// The episode's seed.
    pub seed: u64,
}

/// QEMU with the image, its UART and its monitor on unix sockets; killed on drop.
pub(crate) struct Qemu {
    child: Child,
    uart: UnixStream,
    monitor: BufReader<UnixStream>,
    pub(crate) dir: PathBuf,
    /// `CoreMsg::Stop` frames skipped while waiting for answers (see [`Qemu::start_with`]).
    pub(crate) stops: u32,
    skip_stops: bool,
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn connect(path: &Path, child: &mut Child) -> Result<UnixStream, String> {
    let start = Instant::now();
    loop {
        match UnixStream::connect(path) {
            Ok(s) => return Ok(s),
            Err(e) if start.elapsed() > Duration::from_secs(10) => {
                return Err(format!("cannot reach {}: {e}", path.display()));
            }
            Err(_) => {
                if let Ok(Some(status)) = child.try_wait() {
                    return Err(format!("qemu-system-arm exited early ({status})"));
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }
}

impl Qemu {
    fn start(image: &Path) -> Result<Qemu, String> {
        Qemu::start_with(image, QemuMachine::Lm3s6965evb, &[], None, false)
    }

    /// QEMU with `extra` arguments, its stdout (the firmware's defmt log) into `stdout` if
    /// given; with `skip_stops`, a `CoreMsg::Stop` while waiting for an answer is counted and
    /// skipped, as a host does (under `-icount ... sleep=off` the guest's clock runs at the
    /// emulation's speed, so the fail-safe may fire while the host computes).
    ///
    /// On [`QemuMachine::Netduinoplus2`] it waits a while after connecting: the STM32's
    /// USART drops bytes that arrive before the firmware has enabled it (host-sim's link
    /// waits too).
    pub(crate) fn start_with(
        image: &Path,
        machine: QemuMachine,
        extra: &[&str],
        stdout: Option<&Path>,
        skip_stops: bool,
    ) -> Result<Qemu, String> {
        let dir = std::env::temp_dir().join(format!(
            "flybrain-size-{}-{}",
            std::process::id(),
            image
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let uart = dir.join("uart0.sock");
        let monitor = dir.join("monitor.sock");
        // As host-sim starts it, plus the monitor on a socket of its own.
        let mut child = Command::new("qemu-system-arm")
            .args(machine.args())
            .arg("-nographic")
            .arg("-monitor")
            .arg(format!("unix:{},server=on,wait=off", monitor.display()))
            .args(["-semihosting-config", "enable=on,target=native"])
            .arg("-chardev")
            .arg(format!(
                "socket,id=u0,path={},server=on,wait=on",
                uart.display()
            ))
            .args(["-serial", "chardev:u0"])
            .args(extra)
            .arg("-kernel")
            .arg(image)
            .stdin(Stdio::null())
            .stdout(match stdout {
                Some(path) => Stdio::from(
                    std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?,
                ),
                None => Stdio::null(),
            })
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| {
                format!("cannot start qemu-system-arm: {e} (apt-get install qemu-system-arm)")
            })?;
        let uart = match connect(&uart, &mut child) {
            Ok(s) => s,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(e);
            }
        };
        let monitor = match connect(&monitor, &mut child) {
            Ok(s) => s,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(e);
            }
        };
        let _ = monitor.set_read_timeout(Some(ANSWER_TIMEOUT));
        let _ = uart.set_read_timeout(Some(Duration::from_millis(200)));
        let mut q = Qemu {
            child,
            uart,
            monitor: BufReader::new(monitor),
            dir,
            stops: 0,
            skip_stops,
        };
        q.monitor_until_prompt()?;
        if machine == QemuMachine::Netduinoplus2 {
            std::thread::sleep(Duration::from_millis(500));
        }
        Ok(q)
    }

    /// Reads the monitor's output up to its next `(qemu) ` prompt.
    fn monitor_until_prompt(&mut self) -> Result<String, String> {
        let mut seen = Vec::new();
        let mut byte = [0u8; 1];
        while !seen.ends_with(b"(qemu) ") {
            match self.monitor.read(&mut byte) {
                Ok(1) => seen.push(byte[0]),
                Ok(_) => return Err("QEMU's monitor closed".into()),
                Err(e) => return Err(format!("QEMU's monitor: {e}")),
            }
        }
        Ok(String::from_utf8_lossy(&seen).into_owned())
    }

    fn monitor_command(&mut self, cmd: &str) -> Result<String, String> {
        self.monitor
            .get_mut()
            .write_all(format!("{cmd}\n").as_bytes())
            .map_err(|e| format!("QEMU's monitor: {e}"))?;
        self.monitor_until_prompt()
    }

    fn send(&mut self, msg: &HostMsg) -> Result<(), String> {
        let mut buf = [0u8; MAX_FRAME];
        let frame = encode(msg, &mut buf).map_err(|e| format!("cannot encode {msg:?}: {e:?}"))?;
        self.uart.write_all(frame).map_err(|e| format!("UART: {e}"))
    }

    /// Stops the guest and QEMU (its stdout is complete afterwards).
    pub(crate) fn quit(&mut self) -> Result<(), String> {
        let _ = self.monitor_command("quit");
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Err("QEMU did not quit".into())
    }

    fn request(&mut self, msg: &HostMsg) -> Result<CoreMsg, String> {
        self.send(msg)?;
        let mut decoder = FrameDecoder::new();
        let start = Instant::now();
        let mut chunk = [0u8; 256];
        loop {
            if start.elapsed() > ANSWER_TIMEOUT {
                return Err(format!("no answer to {msg:?} within {ANSWER_TIMEOUT:?}"));
            }
            let n = match self.uart.read(&mut chunk) {
                Ok(0) => return Err("the firmware's UART closed".into()),
                Ok(n) => n,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    continue;
                }
                Err(e) => return Err(format!("UART: {e}")),
            };
            // Strict request/response: the answer is the only frame in flight.
            for &b in &chunk[..n] {
                if let Some(decoded) = decoder.push::<CoreMsg>(b) {
                    match decoded {
                        Ok(CoreMsg::Stop(_)) if self.skip_stops => self.stops += 1,
                        Ok(msg) => return Ok(msg),
                        Err(e) => return Err(format!("bad frame from the firmware: {e:?}")),
                    }
                }
            }
        }
    }
}

/// Runs the rescue scenario's episode (its default seed) with the brain on the firmware
/// `image` under QEMU, then reads how much of the painted stack region the firmware wrote.
pub fn stack_high_water(
    image: &Path,
    scenario: &Path,
    region: (u32, u32),
) -> Result<StackUse, String> {
    let s = rescue_scenario(scenario)?;
    let seed = s.seed;
    let mut q = Qemu::start(image)?;
    let run = episode::<Fixed>(&mut q, &s)?;
    run.agrees()?;
    let steps = run.robot_steps;

    // Stop the guest, save the stack region, count the untouched paint from the bottom.
    let (bottom, top) = region;
    let dump = q.dir.join("stack.bin");
    q.monitor_command("stop")?;
    // The file name quoted: unquoted, `/` would be read as a division in the size argument.
    let out = q.monitor_command(&format!(
        "pmemsave 0x{bottom:08x} {} \"{}\"",
        top - bottom,
        dump.display()
    ))?;
    let mem = std::fs::read(&dump).map_err(|e| {
        // The monitor echoes the command line with terminal escapes: its answer is the last
        // lines before the prompt.
        let answer: Vec<&str> = out.lines().skip(1).collect();
        format!("pmemsave: {e} (QEMU: {})", answer.join(" / ").trim())
    })?;
    if mem.len() != (top - bottom) as usize {
        return Err(format!(
            "pmemsave wrote {} of {} bytes",
            mem.len(),
            top - bottom
        ));
    }
    let untouched = mem
        .chunks_exact(4)
        .take_while(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]) == PAINT)
        .count() as u32;
    if untouched == 0 {
        return Err(
            "no paint left at the bottom of the stack region: not painted, or overflowed".into(),
        );
    }
    Ok(StackUse {
        high_water: (top - bottom) - 4 * untouched,
        robot_steps: steps,
        seed,
    })
}

/// The rescue scenario, refused if its `[brain]` overrides change the rescue preset (the
/// firmware's brain).
pub(crate) fn rescue_scenario(scenario: &Path) -> Result<Scenario, String> {
    let s = Scenario::load(scenario).map_err(|e| e.to_string())?;
    if host_sim::sim::brain_config_2(&s) != BrainConfig::rescue() {
        return Err(format!(
            "{}: its [brain] overrides change the rescue preset",
            scenario.display()
        ));
    }
    Ok(s)
}

/// The outcome of [`episode`].
pub(crate) struct Episode {
    /// Robot steps run.
    pub robot_steps: u32,
    /// Robot steps whose command or digest differed from the in-process twin's, and the
    /// end-of-mission report and digest when they differed.
    pub mismatches: u32,
    /// The first robot step that differed.
    pub first_mismatch: Option<u32>,
}

impl Episode {
    /// An error naming the first robot step where the firmware and its twin differed.
    pub(crate) fn agrees(&self) -> Result<(), String> {
        match self.first_mismatch {
            Some(step) => Err(format!(
                "robot step {step}: the firmware's state differs from the in-process brain's"
            )),
            None => Ok(()),
        }
    }
}

/// The rescue scenario's episode (its default seed) on the firmware behind `q`, as host-sim
/// runs it (`host_sim::sim`): handshake, `Configure { Rescue }`, the world driven by the
/// firmware's commands, an in-process `Brain<S, 2>` twin compared at every robot step, the
/// end-of-mission report and digest queried.
pub(crate) fn episode<S: Scalar>(q: &mut Qemu, s: &Scenario) -> Result<Episode, String> {
    let cfg = BrainConfig::rescue();
    let seed = s.seed;
    q.uart
        .write_all(&[DELIMITER])
        .map_err(|e| format!("UART: {e}"))?;
    match q.request(&HostMsg::Hello {
        protocol: PROTOCOL_VERSION,
        schema: SCHEMA,
    })? {
        CoreMsg::HelloAck {
            protocol, schema, ..
        } => check_hello_ack(protocol, schema).map_err(|m| format!("handshake: {m}"))?,
        other => return Err(format!("handshake: {other:?}")),
    }
    q.send(&HostMsg::Configure {
        preset: Preset::Rescue,
        seed,
    })?;

    let mut world = World::new(s, seed);
    let mut twin = Brain::<S, 2>::new(&cfg, seed);
    let mut run = Episode {
        robot_steps: 0,
        mismatches: 0,
        first_mismatch: None,
    };
    let (mut homing_seen, mut at_home) = (false, 0);
    for step in 1..=s.robot_steps {
        let frame: SensorFrame = world.sense(step);
        let local = twin.step(&frame);
        let (cmd, telemetry) = match q.request(&HostMsg::Sensors(frame))? {
            CoreMsg::Command(cmd, telemetry) => (cmd, telemetry),
            other => return Err(format!("robot step {step}: {other:?}")),
        };
        if telemetry.digest != local.telemetry.digest || cmd != local.command {
            run.mismatches += 1;
            run.first_mismatch.get_or_insert(step);
        }
        world.execute(&cmd);
        run.robot_steps = step;
        homing_seen |= cmd.behavior == brain_core::Behavior::Homing;
        if cmd.behavior == brain_core::Behavior::Rest
            && cmd.reason == brain_core::Reason::Eb
            && homing_seen
        {
            at_home += 1;
            if at_home >= 2 {
                break;
            }
        }
    }
    // The end of the mission: the report and a digest, as the host asks for them.
    match q.request(&HostMsg::Query(QueryKind::Targets))? {
        CoreMsg::Report(r) if r.as_slice() == twin.report() => {}
        CoreMsg::Report(_) if run.mismatches > 0 => run.mismatches += 1,
        other => return Err(format!("target report: {other:?}")),
    }
    match q.request(&HostMsg::Query(QueryKind::Digest))? {
        CoreMsg::Digest(d) if d == twin.digest() => {}
        CoreMsg::Digest(_) if run.mismatches > 0 => run.mismatches += 1,
        other => return Err(format!("digest query: {other:?}")),
    }
    Ok(run)
}

/// `n` with thousands separators.
pub(crate) fn bytes(n: u32) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Draws flash and RAM against their budgets into `out_dir` (`size.svg`, `size.png`).
fn figure(st: &StaticSize, stack: &StackUse, out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let total = st.static_ram + stack.high_water;
    let pct = |v: u32, budget: u32| 100.0 * f64::from(v) / f64::from(budget);
    let bars = host_sim::figures::Bars {
        title: "Firmware size against its budgets (rescue image, Cortex-M3)".into(),
        subtitle: format!(
            "cargo xtask size: flash from the ELF; RAM = static + stack high-water mark of a rescue episode (seed {}, {} robot steps) under QEMU",
            stack.seed, stack.robot_steps
        ),
        x_label: "percent of the budget".into(),
        rows: vec![
            (
                "flash".into(),
                pct(st.flash, FLASH_BUDGET),
                format!("{} of {} B", bytes(st.flash), bytes(FLASH_BUDGET)),
            ),
            (
                "RAM".into(),
                pct(total, RAM_BUDGET),
                format!(
                    "{} of {} B ({} static + {} stack)",
                    bytes(total),
                    bytes(RAM_BUDGET),
                    bytes(st.static_ram),
                    bytes(stack.high_water)
                ),
            ),
        ],
        log: false,
        limit: Some((100.0, "budget".into())),
    };
    host_sim::figures::write_bars(&bars, out_dir, "size").map_err(|e| e.to_string())
}

/// Whether a symbol is floating-point code: a soft-float routine of compiler-builtins (the
/// ARM EABI names and the generic ones) or a libm function.
fn is_floating_point(name: &str) -> bool {
    const EABI: [&str; 12] = [
        "__aeabi_d",
        "__aeabi_f",
        "__aeabi_i2d",
        "__aeabi_ui2d",
        "__aeabi_l2d",
        "__aeabi_ul2d",
        "__aeabi_i2f",
        "__aeabi_ui2f",
        "__aeabi_l2f",
        "__aeabi_ul2f",
        "__aeabi_cdcmp",
        "__aeabi_cfcmp",
    ];
    let generic = name.starts_with("__")
        && ["df3", "sf3", "df2", "sf2", "dfsi", "sfsi", "sidf", "sisf"]
            .iter()
            .any(|end| name.ends_with(end));
    EABI.iter().any(|p| name.starts_with(p)) || generic || name.contains("4libm")
}

/// Prints the report and draws it into `out_dir`; `Err` when a budget or a check fails.
pub fn report(image: &Path, scenario: &Path, out_dir: &Path) -> Result<(), String> {
    let st = static_size(image)?;
    let stack = stack_high_water(image, scenario, st.stack_region)?;
    let total = st.static_ram + stack.high_water;
    let files = figure(&st, &stack, out_dir)?;
    println!(
        "size: figure {}",
        files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let verdict = |ok: bool| if ok { "ok" } else { "OVER BUDGET" };
    let flash_ok = st.flash <= FLASH_BUDGET;
    let ram_ok = total <= RAM_BUDGET;
    let sections: Vec<String> = st
        .sections
        .iter()
        .map(|(n, s)| format!("{n} {}", bytes(*s)))
        .collect();
    println!("size of {} (the rescue image)", image.display());
    println!("  sections: {}", sections.join(", "));
    println!(
        "  flash      text + rodata + data   {:>7} B   budget {:>6} B   {}",
        bytes(st.flash),
        bytes(FLASH_BUDGET),
        verdict(flash_ok)
    );
    println!(
        "  RAM        data + bss (static)    {:>7} B",
        bytes(st.static_ram)
    );
    println!(
        "             stack high-water       {:>7} B   (rescue episode, seed {}, {} robot steps under QEMU)",
        bytes(stack.high_water),
        stack.seed,
        stack.robot_steps
    );
    println!(
        "             total                  {:>7} B   budget {:>6} B   {}",
        bytes(total),
        bytes(RAM_BUDGET),
        verdict(ram_ok)
    );
    let fmt_ok = st.fmt_symbols == 0;
    println!(
        "  core::fmt  {}",
        if fmt_ok {
            "absent".to_string()
        } else {
            format!(
                "{} symbols: it should stay out of the image",
                st.fmt_symbols
            )
        }
    );
    let float_ok = st.soft_float_symbols.is_empty();
    println!(
        "  floating point  {}",
        if float_ok {
            "absent".to_string()
        } else {
            format!(
                "{} (it should stay out of the fixed-point image)",
                st.soft_float_symbols.join(" ")
            )
        }
    );
    if flash_ok && ram_ok && fmt_ok && float_ok {
        println!("size: pass");
        Ok(())
    } else {
        println!("size: FAIL");
        Err("the firmware image is over its budget or links code it should not".into())
    }
}

#[cfg(test)]
mod tests {
    use super::is_floating_point;

    #[test]
    fn floating_point_symbols_are_recognised() {
        for name in [
            "__aeabi_dadd",
            "__aeabi_dcmpeq",
            "__aeabi_d2f",
            "__aeabi_ui2d",
            "__aeabi_fmul",
            "__aeabi_i2f",
            "__adddf3",
            "__mulsf3",
            "__fixdfsi",
            "_ZN4libm4math3exp3exp17h0123456789abcdefE",
        ] {
            assert!(is_floating_point(name), "{name}");
        }
        for name in [
            "__aeabi_memcpy8",
            "__aeabi_llsr",
            "__aeabi_uldivmod",
            "_ZN10brain_core6scalar9FixedCoef3new17h0123456789abcdefE",
            "main",
        ] {
            assert!(!is_floating_point(name), "{name}");
        }
    }
}
