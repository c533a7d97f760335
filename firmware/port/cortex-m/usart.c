/*
 * USART1 driver: see usart.h. The rings are single-producer single-consumer
 * (receive: the interrupt writes, the main loop reads; transmit: the main
 * loop only), indexed by free-running counters.
 */
#include "usart.h"

#include "clock.h"
#include "cortex_m4.h"
#include "stm32f4.h"

static uint8_t rx_ring[USART_RX_RING];
static volatile uint32_t rx_head; /* written by the interrupt */
static uint32_t rx_tail;
static volatile uint32_t rx_lost;
static uint32_t rx_lost_taken;
static uint8_t tx_ring[USART_TX_RING];
static uint32_t tx_head;
static uint32_t tx_tail;

void USART1_IRQHandler(void);

void usart1_init(uint32_t pclk2_hz, uint32_t baud)
{
    clock_enable_usart1();
    stm32_usart_t *u = STM32_USART1;
    u->CR1 = 0u;
    /* Oversampling by 16: BRR = f / baud, mantissa and fraction together. */
    u->BRR = baud != 0u ? (pclk2_hz + baud / 2u) / baud : 0u;
    u->CR2 = 0u;
    u->CR3 = 0u;
    u->CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    nvic_set_priority(USART1_IRQN, 0x40u);
    nvic_enable_irq(USART1_IRQN);
}

void USART1_IRQHandler(void)
{
    stm32_usart_t *u = STM32_USART1;
    for (;;) {
        const uint32_t sr = u->SR;
        if ((sr & (USART_SR_RXNE | USART_SR_ORE)) == 0u) {
            return;
        }
        /* Reading SR then DR clears RXNE and ORE. */
        const uint8_t c = (uint8_t)u->DR;
        if ((sr & USART_SR_ORE) != 0u) {
            rx_lost = rx_lost + 1u;
        }
        if ((sr & USART_SR_RXNE) == 0u) {
            continue;
        }
        const uint32_t head = rx_head;
        if (head - rx_tail >= USART_RX_RING) {
            rx_lost = rx_lost + 1u;
        } else {
            rx_ring[head % USART_RX_RING] = c;
            rx_head = head + 1u;
        }
    }
}

size_t usart1_read(uint8_t *buf, size_t max)
{
    size_t k = 0u;
    const uint32_t head = rx_head;
    while (k < max && rx_tail != head) {
        buf[k] = rx_ring[rx_tail % USART_RX_RING];
        k++;
        rx_tail++;
    }
    return k;
}

size_t usart1_write(const uint8_t *buf, size_t n)
{
    if (n > USART_TX_RING - (tx_head - tx_tail)) {
        return 0u;
    }
    for (size_t i = 0; i < n; i++) {
        tx_ring[(tx_head + i) % USART_TX_RING] = buf[i];
    }
    tx_head += (uint32_t)n;
    return n;
}

void usart1_poll_tx(void)
{
    stm32_usart_t *u = STM32_USART1;
    while (tx_tail != tx_head && (u->SR & USART_SR_TXE) != 0u) {
        u->DR = tx_ring[tx_tail % USART_TX_RING];
        tx_tail++;
    }
}

size_t usart1_tx_pending(void)
{
    return tx_head - tx_tail;
}

size_t usart1_rx_pending(void)
{
    return rx_head - rx_tail;
}

uint32_t usart1_take_rx_lost(void)
{
    const uint32_t now = rx_lost;
    const uint32_t d = now - rx_lost_taken;
    rx_lost_taken = now;
    return d;
}

void usart1_write_direct(const uint8_t *buf, size_t n, uint32_t polls)
{
    stm32_usart_t *u = STM32_USART1;
    for (size_t i = 0; i < n; i++) {
        for (uint32_t k = 0; k < polls && (u->SR & USART_SR_TXE) == 0u; k++) {
        }
        u->DR = buf[i];
    }
}
