//! The firmware under QEMU, over its UART on a unix socket.
//!
//! QEMU is started as
//! `qemu-system-arm -cpu cortex-m3 -machine lm3s6965evb -nographic -monitor none
//! -semihosting-config enable=on,target=native -chardev socket,id=u0,path=SOCK,server=on,wait=on
//! -serial chardev:u0 -kernel ELF`: a unix socket per link, so that parallel runs never clash on
//! a port. QEMU is killed when the link is dropped.
//!
//! The STM32F405 image ([`QemuMachine::Netduinoplus2`]) runs as
//! `qemu-system-arm -machine netduinoplus2 ...` with the same options (the machine sets its
//! Cortex-M4 itself); its USART1 is the first `-serial`.

use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use brain_core::{MotorCommand, SensorFrame, TargetReport, Telemetry};
use hil_protocol::{CoreMsg, Preset, StopReason};

use super::{FramedLink, Link, LinkError, LinkStats, POLL, RetryPolicy};

/// The firmware image that `cargo xtask firmware` builds.
pub fn default_image() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware/target/thumbv7m-none-eabi/release/flybrain-firmware")
}

/// The image with the 4-drive brain of the BSN test as well (feature `bsn-test`), which
/// `cargo xtask firmware` builds beside [`default_image`] (the 2-drive brain only, to stay in
/// the flash budget).
pub fn bsn_image() -> PathBuf {
    default_image().with_file_name("flybrain-firmware-bsn-test")
}

/// The STM32F405 image (`--no-default-features --features stm32f405,defmt --target
/// thumbv7em-none-eabihf`), which `cargo xtask firmware` builds too; it runs on
/// [`QemuMachine::Netduinoplus2`].
pub fn stm32f405_image() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware/target/thumbv7em-none-eabihf/release/flybrain-firmware")
}

/// The QEMU machine a firmware image is built for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QemuMachine {
    /// TI LM3S6965 evaluation board (Cortex-M3): the default image, UART0.
    Lm3s6965evb,
    /// Netduino Plus 2 (STM32F405, Cortex-M4F): the `stm32f405` image, USART1.
    Netduinoplus2,
}

impl QemuMachine {
    /// The CPU and machine options of `qemu-system-arm`.
    pub fn args(self) -> &'static [&'static str] {
        match self {
            QemuMachine::Lm3s6965evb => &["-cpu", "cortex-m3", "-machine", "lm3s6965evb"],
            // The machine has its SoC's Cortex-M4 (FPU included); no `-cpu` needed.
            QemuMachine::Netduinoplus2 => &["-machine", "netduinoplus2"],
        }
    }

    /// How long the host waits after connecting before it speaks. QEMU starts the firmware
    /// only once the socket is connected, and the STM32's USART (as on silicon) drops what
    /// arrives before the firmware has enabled it; the LM3S6965's UART model takes bytes at
    /// any time. A host that speaks too early loses its first request and sends it again after
    /// the answer timeout, so this only saves time.
    fn boot_settle(self) -> Duration {
        match self {
            QemuMachine::Lm3s6965evb => Duration::ZERO,
            QemuMachine::Netduinoplus2 => Duration::from_millis(200),
        }
    }
}

/// Checks that `image` is a file QEMU can run as the firmware: it exists, and is an ARM ELF
/// executable (its identification bytes and `e_machine`). [`QemuLink`] checks it before it
/// starts QEMU; a command can check it before any other work.
pub fn check_image(image: &Path) -> Result<(), LinkError> {
    if !image.is_file() {
        return Err(LinkError::NoImage(image.to_path_buf()));
    }
    check_arm_elf(image)
}

/// Checks that `image` starts as a 32-bit little-endian ARM ELF file does (its identification
/// bytes and `e_machine`): QEMU runs anything it is given as a kernel, and a file that is not
/// a firmware image leaves it spinning and the link waiting for a handshake that never comes.
fn check_arm_elf(image: &Path) -> Result<(), LinkError> {
    /// `e_machine` of ARM (the ELF specification's `EM_ARM`).
    const EM_ARM: u16 = 40;
    let mut head = [0u8; 20];
    let not = |why| LinkError::NotAnImage {
        path: image.to_path_buf(),
        why,
    };
    let mut file = std::fs::File::open(image)?;
    std::io::Read::read_exact(&mut file, &mut head).map_err(|_| not("it is too short"))?;
    if head[..4] != *b"\x7fELF" {
        return Err(not("it is not an ELF file"));
    }
    // EI_CLASS 1: 32-bit; EI_DATA 1: little-endian.
    if head[4] != 1 || head[5] != 1 {
        return Err(not("it is not a 32-bit little-endian ELF file"));
    }
    if u16::from_le_bytes([head[18], head[19]]) != EM_ARM {
        return Err(not("it is an ELF file for another processor than ARM"));
    }
    Ok(())
}

/// How long QEMU may take to open its UART socket.
const BOOT_TIMEOUT: Duration = Duration::from_secs(10);

/// The QEMU process; killed, and its socket removed, on drop.
struct Emulator {
    child: Child,
    socket: PathBuf,
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.socket);
    }
}

/// The firmware under QEMU, with the brain configured, over the UART socket (`T` = a
/// [`UnixStream`], or one wrapped, e.g. in a [`FaultyTransport`](super::FaultyTransport)).
pub struct QemuLink<T = UnixStream> {
    // Field order: the link (socket) closes before the emulator is killed.
    link: FramedLink<T>,
    _emulator: Emulator,
}

impl QemuLink {
    /// Starts QEMU with `image`, performs the handshake and configures `preset` with `seed`.
    pub fn start(image: &Path, preset: Preset, seed: u64) -> Result<QemuLink, LinkError> {
        QemuLink::start_logged(image, preset, seed, None)
    }

    /// [`start`](Self::start), and with `firmware_log` QEMU's stdout — the firmware's defmt
    /// log over semihosting — goes to that file (created), for
    /// [`firmware_log::decode_files`](crate::firmware_log::decode_files) with `image`.
    /// Without it, stdout goes nowhere.
    pub fn start_logged(
        image: &Path,
        preset: Preset,
        seed: u64,
        firmware_log: Option<&Path>,
    ) -> Result<QemuLink, LinkError> {
        QemuLink::start_with(image, preset, seed, RetryPolicy::QEMU, firmware_log, |s| s)
    }

    /// [`start_logged`](Self::start_logged) on `machine`.
    pub fn start_on(
        machine: QemuMachine,
        image: &Path,
        preset: Preset,
        seed: u64,
        firmware_log: Option<&Path>,
    ) -> Result<QemuLink, LinkError> {
        QemuLink::start_on_with(
            machine,
            image,
            preset,
            seed,
            RetryPolicy::QEMU,
            firmware_log,
            |s| s,
        )
    }
}

impl<T: std::io::Read + std::io::Write + Send> QemuLink<T> {
    /// [`QemuLink::start_logged`] with a retry policy and the UART stream wrapped by `wrap`.
    pub fn start_with(
        image: &Path,
        preset: Preset,
        seed: u64,
        policy: RetryPolicy,
        firmware_log: Option<&Path>,
        wrap: impl FnOnce(UnixStream) -> T,
    ) -> Result<QemuLink<T>, LinkError> {
        QemuLink::start_on_with(
            QemuMachine::Lm3s6965evb,
            image,
            preset,
            seed,
            policy,
            firmware_log,
            wrap,
        )
    }

    /// [`QemuLink::start_with`] on `machine`.
    pub fn start_on_with(
        machine: QemuMachine,
        image: &Path,
        preset: Preset,
        seed: u64,
        policy: RetryPolicy,
        firmware_log: Option<&Path>,
        wrap: impl FnOnce(UnixStream) -> T,
    ) -> Result<QemuLink<T>, LinkError> {
        check_image(image)?;
        let stdout = match firmware_log {
            Some(path) => Stdio::from(std::fs::File::create(path)?),
            None => Stdio::null(),
        };
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let socket =
            std::env::temp_dir().join(format!("flybrain-uart-{}-{n}.sock", std::process::id()));
        let _ = std::fs::remove_file(&socket);
        let program = "qemu-system-arm";
        let child = Command::new(program)
            .args(machine.args())
            .args([
                "-nographic",
                "-monitor",
                "none",
                "-semihosting-config",
                "enable=on,target=native",
                "-chardev",
            ])
            .arg(format!(
                "socket,id=u0,path={},server=on,wait=on",
                socket.display()
            ))
            .args(["-serial", "chardev:u0", "-kernel"])
            .arg(image)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| LinkError::Spawn {
                program: program.into(),
                message: e.to_string(),
            })?;
        let emulator = Emulator { child, socket };
        let start = Instant::now();
        let stream = loop {
            match UnixStream::connect(&emulator.socket) {
                Ok(s) => break s,
                Err(e) if start.elapsed() > BOOT_TIMEOUT => {
                    return Err(LinkError::Connect {
                        place: emulator.socket.display().to_string(),
                        message: format!("{e}: QEMU did not open the firmware's UART"),
                    });
                }
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        stream.set_read_timeout(Some(POLL))?;
        std::thread::sleep(machine.boot_settle());
        let place = match machine {
            QemuMachine::Lm3s6965evb => format!("qemu:{}", image.display()),
            QemuMachine::Netduinoplus2 => format!("qemu-stm32f405:{}", image.display()),
        };
        let link = FramedLink::open(wrap(stream), place, policy, preset, seed)?;
        Ok(QemuLink {
            link,
            _emulator: emulator,
        })
    }

    /// The link inside (for its transport).
    pub fn framed(&self) -> &FramedLink<T> {
        &self.link
    }

    /// See [`FramedLink::wait_for`].
    pub fn wait_for(&mut self, timeout: Duration) -> Result<Option<CoreMsg>, LinkError> {
        self.link.wait_for(timeout)
    }

    /// See [`FramedLink::stops`].
    pub fn stops(&self) -> &[StopReason] {
        self.link.stops()
    }

    /// See [`FramedLink::failsafe_timeout`].
    pub fn failsafe_timeout(&self) -> Duration {
        self.link.failsafe_timeout()
    }
}

impl<T: std::io::Read + std::io::Write + Send> Link for QemuLink<T> {
    fn step(&mut self, frame: &SensorFrame) -> Result<(MotorCommand, Telemetry), LinkError> {
        self.link.step(frame)
    }

    fn report(&mut self) -> Result<Vec<TargetReport>, LinkError> {
        self.link.report()
    }

    fn digest(&mut self) -> Result<u64, LinkError> {
        self.link.digest()
    }

    fn stats(&self) -> LinkStats {
        self.link.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_arm_elf_file_passes_as_a_firmware_image() {
        let dir = std::env::temp_dir().join(format!("flybrain-elf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = dir.join("text");
        std::fs::write(&text, "root:x:0:0:root:/root:/bin/bash\n").unwrap();
        let short = dir.join("short");
        std::fs::write(&short, b"\x7fELF").unwrap();
        let mut arm = b"\x7fELF\x01\x01\x01".to_vec();
        arm.resize(18, 0);
        arm.extend_from_slice(&40u16.to_le_bytes());
        let arm_path = dir.join("arm");
        std::fs::write(&arm_path, &arm).unwrap();
        let why = |p: &Path| match check_arm_elf(p) {
            Err(LinkError::NotAnImage { why, .. }) => why,
            other => panic!("{p:?}: {other:?}"),
        };
        assert_eq!(why(&text), "it is not an ELF file");
        assert_eq!(why(&short), "it is too short");
        // This test program: an ELF file for the host (64-bit x86-64 here), not for ARM.
        let host = std::env::current_exe().unwrap();
        assert!(why(&host).contains("ELF file"), "{}", why(&host));
        assert!(check_arm_elf(&arm_path).is_ok());
        let err = check_arm_elf(&text).unwrap_err().to_string();
        assert!(err.contains(&text.display().to_string()) && err.contains("not a firmware image"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
