//! Reading the ELF: the flash image (`.bin`, Intel `.hex`) and the section sizes.
//!
//! Done here with the `object` crate rather than `objcopy`/`size`, so nothing beyond the
//! pinned Rust toolchain is needed.

use anyhow::{Context, Result, bail};
use object::elf::PT_LOAD;
use object::read::elf::{ElfFile32, ProgramHeader};
use object::{Endianness, Object, ObjectSection, SectionFlags};

/// The bytes that go to flash, from the lowest load address up.
#[derive(Debug)]
pub struct FlashImage {
    /// Load address of `bytes[0]`.
    pub base: u32,
    /// Contents; gaps between segments are 0xFF (erased flash).
    pub bytes: Vec<u8>,
    /// Entry point (the reset handler).
    pub entry: u32,
}

/// Collects the loadable segments (at their load addresses: `.data` goes to flash after the
/// code, and cortex-m-rt copies it to RAM at boot).
pub fn load_image(data: &[u8]) -> Result<FlashImage> {
    let elf = ElfFile32::<Endianness>::parse(data).context("parsing the firmware ELF")?;
    let e = elf.endian();
    let mut segments = Vec::new();
    for ph in elf.elf_program_headers() {
        if ph.p_type(e) != PT_LOAD || ph.p_filesz(e) == 0 {
            continue;
        }
        let bytes = ph
            .data(e, data)
            .map_err(|_| anyhow::anyhow!("segment data out of the file"))?;
        segments.push((ph.p_paddr(e), bytes));
    }
    if segments.is_empty() {
        bail!("the ELF has no loadable segment");
    }
    let base = segments.iter().map(|s| s.0).min().unwrap_or(0);
    let end = segments
        .iter()
        .map(|s| s.0 as usize + s.1.len())
        .max()
        .unwrap_or(0);
    let mut bytes = vec![0xFF; end - base as usize];
    for (addr, seg) in segments {
        let at = (addr - base) as usize;
        bytes[at..at + seg.len()].copy_from_slice(seg);
    }
    Ok(FlashImage {
        base,
        bytes,
        entry: elf.entry() as u32,
    })
}

/// Checks the image starts with a Cortex-M vector table: the initial stack pointer in RAM
/// (word-aligned) and the reset vector at the entry point, with the Thumb bit.
pub fn check_vector_table(img: &FlashImage) -> Result<()> {
    let word = |i: usize| {
        img.bytes
            .get(i * 4..i * 4 + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(sp), Some(reset)) = (word(0), word(1)) else {
        bail!("the image is too short for a vector table");
    };
    if !(RAM_BASE as u32..RAM_BASE as u32 + 0x0100_0000).contains(&sp.wrapping_sub(1))
        || sp % 8 != 0
    {
        bail!("the initial stack pointer {sp:#010x} is not the top of RAM");
    }
    if reset & 1 == 0 || reset & !1 != img.entry & !1 {
        bail!(
            "the reset vector {reset:#010x} is not the ELF entry {:#010x} in Thumb mode",
            img.entry
        );
    }
    Ok(())
}

/// Intel HEX of the image: extended linear address records, 16-byte data records, the start
/// address and the end-of-file record.
pub fn intel_hex(img: &FlashImage) -> String {
    fn record(out: &mut String, kind: u8, addr: u16, data: &[u8]) {
        let mut sum: u8 = (data.len() as u8)
            .wrapping_add((addr >> 8) as u8)
            .wrapping_add(addr as u8)
            .wrapping_add(kind);
        out.push_str(&format!(":{:02X}{:04X}{:02X}", data.len(), addr, kind));
        for b in data {
            out.push_str(&format!("{b:02X}"));
            sum = sum.wrapping_add(*b);
        }
        out.push_str(&format!("{:02X}\n", sum.wrapping_neg()));
    }
    let mut out = String::new();
    let mut upper = None;
    let mut at = 0usize;
    while at < img.bytes.len() {
        let addr = img.base.wrapping_add(at as u32);
        if upper != Some(addr >> 16) {
            upper = Some(addr >> 16);
            record(&mut out, 0x04, 0, &((addr >> 16) as u16).to_be_bytes());
        }
        // A record never crosses a 64 KiB boundary: its address is the low 16 bits.
        let room = 0x1_0000 - (addr & 0xFFFF) as usize;
        let len = 16.min(room).min(img.bytes.len() - at);
        record(&mut out, 0x00, addr as u16, &img.bytes[at..at + len]);
        at += len;
    }
    record(&mut out, 0x05, 0, &img.entry.to_be_bytes());
    record(&mut out, 0x01, 0, &[]);
    out
}

/// Flash and static RAM use of an image.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sizes {
    /// Bytes stored in flash: every loadable segment's file bytes (vector table, code,
    /// read-only data, `.data` initialisers).
    pub flash: u64,
    /// Bytes of RAM reserved at link time: `.data`, `.bss`, `.uninit` (the stack is the rest).
    pub static_ram: u64,
}

/// RAM starts here on both boards.
const RAM_BASE: u64 = 0x2000_0000;

/// Measures an image.
pub fn sizes(data: &[u8]) -> Result<Sizes> {
    let elf = ElfFile32::<Endianness>::parse(data).context("parsing the firmware ELF")?;
    let e = elf.endian();
    let flash = elf
        .elf_program_headers()
        .iter()
        .filter(|ph| ph.p_type(e) == PT_LOAD)
        .map(|ph| u64::from(ph.p_filesz(e)))
        .sum();
    let mut static_ram = 0;
    for s in elf.sections() {
        let alloc = match s.flags() {
            SectionFlags::Elf { sh_flags } => sh_flags & u64::from(object::elf::SHF_ALLOC) != 0,
            _ => false,
        };
        if alloc && s.address() >= RAM_BASE {
            static_ram += s.size();
        }
    }
    Ok(Sizes { flash, static_ram })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vector_table_needs_ram_stack_and_thumb_reset() {
        let mut bytes = vec![0u8; 64];
        bytes[..4].copy_from_slice(&0x2002_0000u32.to_le_bytes());
        bytes[4..8].copy_from_slice(&0x0800_0101u32.to_le_bytes());
        let img = FlashImage {
            base: 0x0800_0000,
            bytes,
            entry: 0x0800_0100,
        };
        assert!(check_vector_table(&img).is_ok());
        let mut bad = img;
        bad.bytes[4] = 0x00; // ARM-mode reset vector
        assert!(check_vector_table(&bad).is_err());
    }

    #[test]
    fn intel_hex_records_have_valid_checksums_and_addresses() {
        let img = FlashImage {
            base: 0x0800_FFF8,
            bytes: (0u8..40).collect(),
            entry: 0x0800_0101,
        };
        let hex = intel_hex(&img);
        let lines: Vec<&str> = hex.lines().collect();
        for line in &lines {
            let bytes: Vec<u8> = (1..line.len())
                .step_by(2)
                .map(|i| u8::from_str_radix(&line[i..i + 2], 16).unwrap())
                .collect();
            assert_eq!(
                bytes.iter().fold(0u8, |a, b| a.wrapping_add(*b)),
                0,
                "{line}"
            );
        }
        assert_eq!(lines[0], ":020000040800F2");
        // The 64 KiB boundary at 0x0801_0000 needs a new extended address record.
        assert!(lines.contains(&":020000040801F1"));
        assert_eq!(*lines.last().unwrap(), ":00000001FF");
    }
}
