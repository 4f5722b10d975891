/* Fuzz driver for the frame parser and the board logic, built with AddressSanitizer and UBSan.
   stdin: records of u16 key, u16 length (little-endian) + bytes.  For each record, a fresh parser
   checking frames against the connection `key` reads the bytes and stdout gets one line per valid
   frame, "F version type seq payload-hex", then "E ok oversize cobs length crc".  The Python test
   compares these with its own decoder.  The same bytes also go to one long-lived board, made to
   take the record's key as its connection's (from seq 0) so that fuzzed frames reach its handlers;
   its every reply must parse as a valid frame. */
#include <stdio.h>
#include <stdlib.h>

#include "board.h"

static board_t board;
static frame_parser_t replies;
static uint32_t now_ms;

static void check_board_replies(void)
{
    uint8_t out[64];
    size_t n;
    while ((n = board_tx_take(&board, out, sizeof out)) > 0)
        for (size_t i = 0; i < n; i++) {
            frame_status_t s = frame_parser_feed(&replies, out[i]);
            if (s != FRAME_NONE && s != FRAME_OK) {
                fprintf(stderr, "board sent an invalid frame (status %d)\n", s);
                abort();
            }
        }
}

static void run_record(uint16_t key, const uint8_t *data, size_t len)
{
    static frame_parser_t p;
    frame_parser_init(&p);
    p.key = key;
    board.rx.key = key;
    board.last_rx_seq = 0;
    for (size_t i = 0; i < len; i++) {
        if (frame_parser_feed(&p, data[i]) == FRAME_OK) {
            printf("F %u %u %u ", p.frame.version, p.frame.type, p.frame.seq);
            for (int k = 0; k < p.frame.len; k++)
                printf("%02x", p.frame.payload[k]);
            printf("\n");
        }
        board_receive(&board, data[i], now_ms);
    }
    printf("E %u %u %u %u %u\n", p.count.ok, p.count.oversize, p.count.cobs, p.count.length,
           p.count.crc);
    fflush(stdout);

    board_inputs_t in = {(int32_t)len, -(int32_t)len, {400, 800, 1200, 2000, 3000}};
    now_ms += 20;
    board_poll(&board, now_ms);
    board_control_step(&board, &in, now_ms);
    check_board_replies();
}

int main(void)
{
    static uint8_t data[65536];
    uint8_t head[4];
    board_init(&board, 0);
    frame_parser_init(&replies);
    while (fread(head, 1, 4, stdin) == 4) {
        uint16_t key = (uint16_t)(head[0] | (head[1] << 8));
        size_t len = (size_t)head[2] | ((size_t)head[3] << 8);
        if (fread(data, 1, len, stdin) != len)
            return 1;
        run_record(key, data, len);
    }
    return 0;
}
