//! Just enough of ELF32 (little-endian, as the Cortex-M images are) to size an image: the
//! allocated sections and the symbol table.

/// An allocated section of the image.
pub struct Section {
    /// Its name (`.text`, `.bss`, ...).
    pub name: String,
    /// Its (virtual) address.
    pub addr: u32,
    /// Its size in bytes.
    pub size: u32,
    /// Whether the file holds its contents (`false` for `.bss`-like sections, `SHT_NOBITS`).
    pub has_contents: bool,
}

/// A symbol of the image.
pub struct Symbol {
    /// Its (mangled) name.
    pub name: String,
    /// Its value: the address, for code and data.
    pub value: u32,
}

/// What an image is made of.
pub struct Elf {
    /// The sections that occupy memory on the target (`SHF_ALLOC`), in file order.
    pub sections: Vec<Section>,
    /// Every named symbol.
    pub symbols: Vec<Symbol>,
}

const SHT_SYMTAB: u32 = 2;
const SHT_NOBITS: u32 = 8;
const SHF_ALLOC: u32 = 2;

fn u16_at(b: &[u8], at: usize) -> Result<u16, String> {
    b.get(at..at + 2)
        .map(|s| u16::from_le_bytes([s[0], s[1]]))
        .ok_or_else(|| format!("truncated ELF (offset {at})"))
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or_else(|| format!("truncated ELF (offset {at})"))
}

/// The NUL-terminated string at `at` in the string table `table`.
fn str_at(table: &[u8], at: usize) -> String {
    let rest = table.get(at..).unwrap_or(&[]);
    let end = rest.iter().position(|&c| c == 0).unwrap_or(rest.len());
    String::from_utf8_lossy(&rest[..end]).into_owned()
}

impl Elf {
    /// Parses an ELF32 little-endian image.
    pub fn parse(b: &[u8]) -> Result<Elf, String> {
        if b.get(..4) != Some(b"\x7fELF".as_slice()) {
            return Err("not an ELF file".into());
        }
        if b.get(4) != Some(&1) || b.get(5) != Some(&1) {
            return Err("not a 32-bit little-endian ELF (the Cortex-M image is)".into());
        }
        let shoff = u32_at(b, 0x20)? as usize;
        let shentsize = u16_at(b, 0x2E)? as usize;
        let shnum = u16_at(b, 0x30)? as usize;
        let shstrndx = u16_at(b, 0x32)? as usize;
        if shentsize < 40 {
            return Err(format!("section header entries of {shentsize} bytes"));
        }
        struct Raw {
            name: u32,
            kind: u32,
            flags: u32,
            addr: u32,
            offset: u32,
            size: u32,
            link: u32,
        }
        let mut raw = Vec::with_capacity(shnum);
        for i in 0..shnum {
            let h = shoff + i * shentsize;
            raw.push(Raw {
                name: u32_at(b, h)?,
                kind: u32_at(b, h + 4)?,
                flags: u32_at(b, h + 8)?,
                addr: u32_at(b, h + 12)?,
                offset: u32_at(b, h + 16)?,
                size: u32_at(b, h + 20)?,
                link: u32_at(b, h + 24)?,
            });
        }
        let contents = |s: &Raw| -> Result<&[u8], String> {
            let (start, len) = (s.offset as usize, s.size as usize);
            b.get(start..start + len)
                .ok_or_else(|| "a section lies outside the file".to_string())
        };
        let shstr = raw
            .get(shstrndx)
            .ok_or("no section name table")
            .map(&contents)??;
        let sections = raw
            .iter()
            .filter(|s| s.flags & SHF_ALLOC != 0)
            .map(|s| Section {
                name: str_at(shstr, s.name as usize),
                addr: s.addr,
                size: s.size,
                has_contents: s.kind != SHT_NOBITS,
            })
            .collect();
        let mut symbols = Vec::new();
        for s in raw.iter().filter(|s| s.kind == SHT_SYMTAB) {
            let table = contents(s)?;
            let strtab = raw
                .get(s.link as usize)
                .ok_or("symbol table without strings")
                .map(&contents)??;
            for entry in table.chunks_exact(16) {
                let name = str_at(strtab, u32_at(entry, 0)? as usize);
                if !name.is_empty() {
                    symbols.push(Symbol {
                        name,
                        value: u32_at(entry, 4)?,
                    });
                }
            }
        }
        Ok(Elf { sections, symbols })
    }

    /// The value of the symbol `name`.
    pub fn symbol(&self, name: &str) -> Option<u32> {
        self.symbols
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.value)
    }
}
