/* Processor-in-the-loop harness: runs the firmware ELF on an emulated ATmega2560 (simavr) in lockstep
 * with a controller on stdin/stdout. UART0 is bridged by simavr's uart_pty part to a pseudo-terminal
 * whose path is the first line printed ("pty /dev/pts/N").
 *
 * Commands, one per line; each gets one reply line ("err ..." on failure):
 *   run N K     wait until the K bytes just written to the pty have entered the emulated UART, then
 *               emulate N cycles, spreading the pending encoder edges evenly over them.
 *               -> "ok <cycle> <uart bytes sent by the board since start>", or "err cpu stopped
 *               (crashed) at pc <byte address> sp <stack pointer> cycle <n>"
 *   adc CH MV   analog input CH (0..15) at MV millivolts                    -> "ok"
 *   enc R L     encoder counts (signed) the right and left wheels turn during the next run -> "ok"
 *   motor       -> "motor <right> <left>": signed PWM -255..255 read from the timer and port registers
 *   step        -> "step <count> <cycles of the last control step> <max cycles>" (D13 high time)
 *   watch ADDR  time the calls of the function at flash byte address ADDR (hex, from avr-nm): from
 *               its first instruction until the stack pointer is back above its return address -> "ok"
 *   call        -> "call <count> <cycles of the last call> <max cycles>" of the watched function
 *   cycle       -> "cycle <n>"
 *   quit
 *
 * Determinism: the emulated chip only runs inside "run", in this thread. uart_pty's own thread reads
 * the pty, at host-dependent moments, into uart_pty's FIFO; simavr 1.6 (Debian 12) moves bytes from
 * there into the UART only from its XON hook, i.e. whenever the firmware happens to read the UART.
 * Instead, "run" first waits, in host time, until the K announced bytes are in that FIFO, then hands
 * them all to the UART at the current cycle, and only then emulates. The UART delivers them to the
 * firmware at line rate from that cycle on. The host's bytes of a step thus enter at a cycle fixed by
 * the command sequence alone, whatever the host's speed; the controller keeps K under the UART's
 * 64-byte input FIFO. Output is counted as well: after a run the controller reads exactly the bytes
 * the board sent up to its end.
 */
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_uart.h"
#include "parts/uart_pty.h"
#include "sim_avr.h"
#include "sim_elf.h"

DEFINE_FIFO(uint8_t, uart_pty_fifo); /* access to uart_pty's FIFO fill level */

/* ATmega2560 data-space addresses (avr-libc iomxx0_1.h; I/O registers are offset by 0x20). */
#define PORTA 0x22
#define PORTE 0x2E
#define PORTH 0x102
#define TCCR3A 0x90
#define OCR3AL 0x98
#define TCCR4A 0xA0
#define OCR4AL 0xA8
#define COMxA1 0x80

/* Mega pins (fapf_mega.ino): D2 = PE4 left A, D3 = PE5 right A, D30 = PC7 left B, D31 = PC6 right B,
   D5 = PE3 / OC3A right enable, D6 = PH3 / OC4A left enable, D24..D27 = PA2..PA5 IN1..IN4, D13 = PB7. */
enum { RIGHT, LEFT };

static avr_t *avr;
static uart_pty_t pty;
static unsigned long uart_in; /* bytes handed to the emulated UART */
static unsigned long uart_in_expected;
static unsigned long uart_out; /* bytes the board sent */
static long pending_edges[2];
static avr_cycle_count_t step_start, step_last, step_max;
static unsigned long step_count;
static uint32_t watch_pc;  /* byte address of the watched function, 0: none */
static uint16_t call_sp;   /* stack pointer at its entry (return address pushed), 0: not in it */
static avr_cycle_count_t call_start, call_last, call_max;
static unsigned long call_count;

static void on_uart_delivered(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)value, (void)param;
    uart_in++;
}

static void on_uart_output(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)value, (void)param;
    uart_out++;
}

static void on_step_pin(avr_irq_t *irq, uint32_t value, void *param)
{
    static int high;
    (void)irq, (void)param;
    if (value) {
        step_start = avr->cycle;
        high = 1;
        return;
    }
    if (!high)
        return; /* setup() driving the pin low, not the end of a step */
    high = 0;
    step_last = avr->cycle - step_start;
    step_max = step_last > step_max ? step_last : step_max;
    step_count++;
}

static void set_pin(char port, int pin, int level)
{
    avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port), pin), level);
}

/* One encoder count: B low (forward) or high, then a pulse on A, whose rising edge the ISR counts.
   simavr 1.6 resets an input pin to its PORT bit whenever the firmware writes that port, so the
   pulse ends low (the PORT bit of an input without pull-up) and B sits on port C, which the firmware
   never writes after setup. */
static void encoder_pulse(int wheel, int forward)
{
    set_pin('C', wheel == LEFT ? 7 : 6, !forward);
    set_pin('E', wheel == LEFT ? 4 : 5, 1);
    set_pin('E', wheel == LEFT ? 4 : 5, 0);
}

/* Bytes written to the pty that have reached uart_pty's FIFO or the UART. */
static unsigned long uart_in_arrived(void)
{
    atomic_thread_fence(memory_order_acquire); /* the pty thread fills buffer and FIFO */
    return uart_in + uart_pty_fifo_get_read_size(&pty.pty.out);
}

/* Waits until the announced bytes have arrived, then hands them to the UART at the current cycle. */
static int deliver_uart_input(void)
{
    struct timespec nap = {0, 100000};
    for (int i = 0; i < 50000 && uart_in_arrived() < uart_in_expected; i++)
        nanosleep(&nap, NULL); /* at most 5 s of host time */
    if (uart_in_arrived() < uart_in_expected)
        return -1;
    while (pty.xon && !uart_pty_fifo_isempty(&pty.pty.out))
        avr_raise_irq(pty.irq + IRQ_UART_PTY_BYTE_OUT, uart_pty_fifo_read(&pty.pty.out));
    return 0;
}

/* After each instruction: entering the watched function, or returning from it (the return pops
   the address its call pushed, so the stack pointer rises above its value at entry). */
static void watch_calls(void)
{
    uint16_t sp = avr->data[R_SPL] | avr->data[R_SPH] << 8;
    if (!call_sp && avr->pc == watch_pc) {
        call_sp = sp;
        call_start = avr->cycle;
    } else if (call_sp && sp > call_sp) {
        call_sp = 0;
        call_last = avr->cycle - call_start;
        call_max = call_last > call_max ? call_last : call_max;
        call_count++;
    }
}

static int run(avr_cycle_count_t n)
{
    avr_cycle_count_t start = avr->cycle, end = start + n, next[2], spacing[2];
    for (int w = 0; w < 2; w++) {
        spacing[w] = n / (labs(pending_edges[w]) + 1);
        next[w] = start + spacing[w];
    }
    while (avr->cycle < end) {
        for (int w = 0; w < 2; w++)
            if (pending_edges[w] && avr->cycle >= next[w]) {
                encoder_pulse(w, pending_edges[w] > 0);
                pending_edges[w] += pending_edges[w] > 0 ? -1 : 1;
                next[w] += spacing[w];
            }
        int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed)
            return -1;
        if (watch_pc)
            watch_calls();
    }
    return 0;
}

/* Signed PWM of one L298N channel: duty from the timer compare register while the PWM output is
   connected, else the plain port level (analogWrite of 0 or 255 disconnects it); sign from IN pins. */
static int motor(int wheel)
{
    uint8_t tccr = avr->data[wheel == RIGHT ? TCCR3A : TCCR4A];
    uint8_t ocr = avr->data[wheel == RIGHT ? OCR3AL : OCR4AL];
    int level = wheel == RIGHT ? (avr->data[PORTE] >> 3) & 1 : (avr->data[PORTH] >> 3) & 1;
    int duty = (tccr & COMxA1) ? ocr : level * 255;
    int shift = wheel == RIGHT ? 2 : 4;
    int forward = (avr->data[PORTA] >> shift) & 1, backward = (avr->data[PORTA] >> (shift + 1)) & 1;
    return forward == backward ? 0 : (forward ? duty : -duty);
}

static void serve(void)
{
    char line[128];
    while (fgets(line, sizeof line, stdin)) {
        unsigned long long n;
        unsigned long k;
        int ch, mv;
        long r, l;
        unsigned int address;
        if (sscanf(line, "run %llu %lu", &n, &k) == 2) {
            uart_in_expected += k;
            if (deliver_uart_input() < 0)
                printf("err uart input not delivered\n");
            else if (run(n) < 0) /* simavr crashes the chip on an invalid opcode or an access
                                    outside RAM; the PC is just past that instruction */
                printf("err cpu stopped (%s) at pc 0x%x sp 0x%x cycle %llu\n",
                       avr->state == cpu_Crashed ? "crashed" : "done", (unsigned)avr->pc,
                       (unsigned)(avr->data[R_SPL] | avr->data[R_SPH] << 8),
                       (unsigned long long)avr->cycle);
            else
                printf("ok %llu %lu\n", (unsigned long long)avr->cycle, uart_out);
        } else if (sscanf(line, "adc %d %d", &ch, &mv) == 2 && ch >= 0 && ch < 16) {
            avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ch), mv);
            printf("ok\n");
        } else if (sscanf(line, "enc %ld %ld", &r, &l) == 2) {
            pending_edges[RIGHT] = r;
            pending_edges[LEFT] = l;
            printf("ok\n");
        } else if (strncmp(line, "motor", 5) == 0) {
            printf("motor %d %d\n", motor(RIGHT), motor(LEFT));
        } else if (strncmp(line, "step", 4) == 0) {
            printf("step %lu %llu %llu\n", step_count, (unsigned long long)step_last,
                   (unsigned long long)step_max);
        } else if (sscanf(line, "watch %x", &address) == 1 && address) {
            watch_pc = address;
            printf("ok\n");
        } else if (strncmp(line, "call", 4) == 0) {
            printf("call %lu %llu %llu\n", call_count, (unsigned long long)call_last,
                   (unsigned long long)call_max);
        } else if (strncmp(line, "cycle", 5) == 0) {
            printf("cycle %llu\n", (unsigned long long)avr->cycle);
        } else if (strncmp(line, "quit", 4) == 0) {
            return;
        } else {
            printf("err unknown command\n");
        }
        fflush(stdout);
    }
}

int main(int argc, char **argv)
{
    /* simavr and its parts print chatter on stdout, our reply channel: send it to stderr meanwhile. */
    int saved = dup(1);
    dup2(2, 1);
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (argc != 2 || elf_read_firmware(argv[1], &fw) != 0) {
        fprintf(stderr, "usage: %s firmware.elf\n", argv[0]);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega2560");
    if (!avr)
        return 2;
    avr_init(avr);
    fw.frequency = 16000000;
    avr_load_firmware(avr, &fw);
    avr->vcc = avr->avcc = avr->aref = 5000; /* mV: the ADC reads against 5 V */

    uart_pty_init(avr, &pty);
    avr_irq_register_notify(pty.irq + IRQ_UART_PTY_BYTE_OUT, on_uart_delivered, NULL);
    uart_pty_connect(&pty, '0');

    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_uart_output, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 7), on_step_pin, NULL);
    for (int ch = 0; ch < 16; ch++)
        avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ch), 0);

    fflush(stdout);
    dup2(saved, 1);
    close(saved);
    printf("pty %s\n", pty.pty.slavename);
    fflush(stdout);
    serve();
    uart_pty_stop(&pty);
    return 0;
}
