//! CRC-16 of Dynamixel Protocol 2.0 packets: polynomial 0x8005, initial value 0,
//! no reflection, no final XOR (CRC-16/BUYPASS), computed over the whole packet from
//! the first header byte up to the last parameter byte, after byte stuffing.

/// The 256-entry lookup table of the Robotis `update_crc` routine, built at compile time.
const TABLE: [u16; 256] = build_table();

const fn build_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = (i as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
}

/// CRC-16 (polynomial 0x8005) of `data`, as Protocol 2.0 appends it (low byte first).
pub fn crc16(data: &[u8]) -> u16 {
    data.iter().fold(0u16, |crc, &byte| {
        let index = ((crc >> 8) as u8 ^ byte) as usize;
        (crc << 8) ^ TABLE[index]
    })
}
