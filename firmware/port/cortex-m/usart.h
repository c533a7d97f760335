/*
 * USART1 of the STM32F405 (0x40011000, APB2; TX PA9, RX PA10, AF7), 8N1, as
 * a byte pipe for the serial-line CAN transport.
 *
 * Receive is interrupt driven: the RXNE interrupt moves each byte into a
 * ring of USART_RX_RING bytes, so a busy control step does not lose bytes;
 * a byte that finds the ring full, and a hardware overrun (ORE), are counted.
 * Transmit is polled from the main loop: usart1_write() queues whole lines
 * in a ring of USART_TX_RING bytes or refuses them, usart1_poll_tx() moves
 * bytes to the data register while it is empty. No function waits without a
 * bound. qemu's stm32f2xx-usart sends a written byte at once, so there TXE
 * is always set.
 */
#ifndef OWMR_USART_H
#define OWMR_USART_H

#include <stddef.h>
#include <stdint.h>

#define USART_RX_RING 256u /* powers of two */
#define USART_TX_RING 512u
#ifndef USART_BAUD
#define USART_BAUD 1000000u /* exact from 84 MHz and from the 16 MHz HSI (BRR 84 / 16) */
#endif

/** Clocks, pins, 8N1 at baud from the APB2 clock pclk2_hz, RXNE interrupt on. */
void usart1_init(uint32_t pclk2_hz, uint32_t baud);

/** Takes up to max received bytes. @return how many. */
size_t usart1_read(uint8_t *buf, size_t max);

/** Queues all n bytes, or none if they do not fit. @return n or 0. */
size_t usart1_write(const uint8_t *buf, size_t n);

/** Moves queued bytes to the transmitter while it takes them. */
void usart1_poll_tx(void);

/** Bytes still queued for transmission. */
size_t usart1_tx_pending(void);

/** Received bytes not yet taken by usart1_read(). */
size_t usart1_rx_pending(void);

/** Received bytes lost (ring full or hardware overrun) since the last call. */
uint32_t usart1_take_rx_lost(void);

/**
 * Fault path: sends n bytes straight to the data register, each after at most
 * `polls` reads of TXE, ignoring the rings. Uses no RAM state.
 */
void usart1_write_direct(const uint8_t *buf, size_t n, uint32_t polls);

#endif /* OWMR_USART_H */
