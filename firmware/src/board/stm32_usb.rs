//! The STM32 board's telemetry port: USB CDC-ACM (`usb-device` + `usbd-serial`) on the
//! Discovery's OTG_FS connector (PA11/PA12, micro-USB CN5), carrying the exo link.
//!
//! USB full speed moves the 463 kB/s of full 1 kHz telemetry (`docs/link.md`), which a UART
//! at a practical baud rate cannot and the ST-LINK/V2's RTT reads are not built for, and it
//! leaves the ST-LINK to probe-rs and defmt. The OTG_FS interrupt runs at the link's priority
//! (below the tick): it services the USB stack, feeds received bytes to the link's
//! [`Receiver`] and writes the [`Transmitter`]'s frames into the CDC endpoint.

use crate::cell::{HandlerCell, TakeOnce};
use crate::telemetry::{Receiver, Transmitter};
use stm32f4xx_hal::otg_fs::{USB, UsbBus, UsbBusType};
use stm32f4xx_hal::pac::{self, Interrupt, interrupt};
use usb_device::bus::UsbBusAllocator;
use usb_device::prelude::*;
use usbd_serial::SerialPort;

/// Priority of the USB interrupt: the link's, below the tick.
pub const PRIORITY: u8 = 0x80;

/// The USB device and the link's two ends, owned by the OTG_FS interrupt.
struct UsbLink {
    device: UsbDevice<'static, UsbBus<USB>>,
    serial: SerialPort<'static, UsbBus<USB>>,
    tx: Transmitter,
    rx: Receiver,
}

static LINK: HandlerCell<UsbLink> = HandlerCell::new();

/// Brings the USB device up (no interrupt yet); false if it was already taken.
pub fn init(usb: USB, tx: Transmitter, rx: Receiver) -> bool {
    // The OUT endpoints' software buffers: EP0 and the CDC data endpoint take 64-byte
    // packets; 2 KiB leaves room (the HAL's example uses 4 KiB).
    static EP_MEMORY: TakeOnce<[u32; 512]> = TakeOnce::new([0; 512]);
    static BUS: TakeOnce<Option<UsbBusAllocator<UsbBusType>>> = TakeOnce::new(None);
    let (Some(ep), Some(bus)) = (EP_MEMORY.take(), BUS.take()) else {
        return false;
    };
    let bus: &'static UsbBusAllocator<UsbBusType> = bus.insert(UsbBusType::new(usb, ep));
    let serial = SerialPort::new(bus);
    // pid.codes' test VID/PID for open-source CDC devices (0x1209/0x0001).
    let Ok(builder) = UsbDeviceBuilder::new(bus, UsbVidPid(0x1209, 0x0001)).strings(&[
        StringDescriptors::default()
            .manufacturer("exo")
            .product("exo telemetry")
            .serial_number("exo-stm32f407"),
    ]) else {
        return false;
    };
    let device = builder.device_class(usbd_serial::USB_CLASS_CDC).build();
    LINK.install(UsbLink {
        device,
        serial,
        tx,
        rx,
    })
}

/// Enables the USB interrupt at the link's priority.
pub fn start() {
    // SAFETY: the interrupt's state is installed; no priority-based critical section involves
    // it; unmasking it is what starts the link.
    unsafe {
        let mut p = cortex_m::Peripherals::steal();
        p.NVIC.set_priority(Interrupt::OTG_FS, PRIORITY);
        cortex_m::peripheral::NVIC::unmask(Interrupt::OTG_FS);
    }
}

/// Asks the interrupt to send what the tick queued.
pub fn kick() {
    cortex_m::peripheral::NVIC::pend(Interrupt::OTG_FS);
}

#[interrupt]
fn OTG_FS() {
    // SAFETY: this handler owns LINK (installed before its interrupt was unmasked).
    unsafe {
        LINK.with(|l| {
            if l.device.poll(&mut [&mut l.serial]) {
                let mut buf = [0u8; 64];
                while let Ok(n) = l.serial.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    for b in &buf[..n] {
                        let _ = l.rx.push(*b);
                    }
                }
            }
            // Write while the endpoint takes bytes; what it refuses waits for the next
            // interrupt (the host's next IN token).
            loop {
                let pending = l.tx.pending();
                if pending.is_empty() {
                    break;
                }
                match l.serial.write(pending) {
                    Ok(n) if n > 0 => l.tx.advance(n),
                    _ => break,
                }
            }
        });
    }
}

/// The OTG_FS peripherals and pins, for [`init`].
pub fn usb(
    global: pac::OTG_FS_GLOBAL,
    device: pac::OTG_FS_DEVICE,
    pwrclk: pac::OTG_FS_PWRCLK,
    pins: (
        stm32f4xx_hal::gpio::PA11<stm32f4xx_hal::gpio::Input>,
        stm32f4xx_hal::gpio::PA12<stm32f4xx_hal::gpio::Input>,
    ),
    clocks: &stm32f4xx_hal::rcc::Clocks,
) -> USB {
    USB::new((global, device, pwrclk), pins, clocks)
}
