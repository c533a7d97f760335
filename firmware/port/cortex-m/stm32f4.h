/*
 * The few STM32F405/407 peripherals the port touches (RM0090): RCC, flash
 * interface, GPIO, USART, IWDG. Register blocks as structs at their bus addresses; only
 * the bits the port uses are named.
 */
#ifndef OWMR_STM32F4_H
#define OWMR_STM32F4_H

#include <stdint.h>

typedef struct {
    volatile uint32_t CR;       /* 0x00 clock control */
    volatile uint32_t PLLCFGR;  /* 0x04 PLL configuration */
    volatile uint32_t CFGR;     /* 0x08 clock configuration */
    volatile uint32_t CIR;      /* 0x0C clock interrupt */
    volatile uint32_t AHB1RSTR; /* 0x10 */
    volatile uint32_t AHB2RSTR; /* 0x14 */
    volatile uint32_t AHB3RSTR; /* 0x18 */
    uint32_t reserved0;
    volatile uint32_t APB1RSTR; /* 0x20 */
    volatile uint32_t APB2RSTR; /* 0x24 */
    uint32_t reserved1[2];
    volatile uint32_t AHB1ENR; /* 0x30 */
    volatile uint32_t AHB2ENR; /* 0x34 */
    volatile uint32_t AHB3ENR; /* 0x38 */
    uint32_t reserved2;
    volatile uint32_t APB1ENR; /* 0x40 */
    volatile uint32_t APB2ENR; /* 0x44 */
} stm32_rcc_t;

typedef struct {
    volatile uint32_t ACR; /* 0x00 access control: wait states, caches */
} stm32_flash_t;

typedef struct {
    volatile uint32_t MODER;   /* 0x00 */
    volatile uint32_t OTYPER;  /* 0x04 */
    volatile uint32_t OSPEEDR; /* 0x08 */
    volatile uint32_t PUPDR;   /* 0x0C */
    volatile uint32_t IDR;     /* 0x10 */
    volatile uint32_t ODR;     /* 0x14 */
    volatile uint32_t BSRR;    /* 0x18 */
    volatile uint32_t LCKR;    /* 0x1C */
    volatile uint32_t AFR[2];  /* 0x20 AFRL, 0x24 AFRH */
} stm32_gpio_t;

typedef struct {
    volatile uint32_t SR;   /* 0x00 status */
    volatile uint32_t DR;   /* 0x04 data */
    volatile uint32_t BRR;  /* 0x08 baud rate */
    volatile uint32_t CR1;  /* 0x0C control 1 */
    volatile uint32_t CR2;  /* 0x10 */
    volatile uint32_t CR3;  /* 0x14 */
    volatile uint32_t GTPR; /* 0x18 */
} stm32_usart_t;

typedef struct {
    volatile uint32_t KR;  /* 0x00 key */
    volatile uint32_t PR;  /* 0x04 prescaler */
    volatile uint32_t RLR; /* 0x08 reload */
    volatile uint32_t SR;  /* 0x0C status */
} stm32_iwdg_t;

#define STM32_RCC ((stm32_rcc_t *)0x40023800u)
#define STM32_FLASH ((stm32_flash_t *)0x40023C00u)
#define STM32_USART1 ((stm32_usart_t *)0x40011000u)
#define STM32_IWDG ((stm32_iwdg_t *)0x40003000u)
#define STM32_GPIOA ((stm32_gpio_t *)0x40020000u)
#define STM32_GPIOB ((stm32_gpio_t *)0x40020400u)

#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_PLLCFGR_SRC_HSE (1u << 22)
#define RCC_CFGR_SW_MASK 0x3u
#define RCC_CFGR_SW_PLL 0x2u
#define RCC_CFGR_SWS_MASK (0x3u << 2)
#define RCC_CFGR_SWS_PLL (0x2u << 2)
#define RCC_CFGR_PPRE1_DIV4 (0x5u << 10)
#define RCC_CFGR_PPRE2_DIV2 (0x4u << 13)
#define RCC_CFGR_PPRE1_MASK (0x7u << 10)
#define RCC_CFGR_PPRE2_MASK (0x7u << 13)
#define RCC_AHB1ENR_GPIOAEN (1u << 0)
#define RCC_AHB1ENR_GPIOBEN (1u << 1)
#define RCC_APB1ENR_CAN1EN (1u << 25)
#define RCC_APB1RSTR_CAN1RST (1u << 25)
#define RCC_APB2ENR_USART1EN (1u << 4)

#define FLASH_ACR_LATENCY_MASK 0x7u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)

#define GPIO_MODE_AF 0x2u
#define GPIO_AF9_CAN1 9u
#define GPIO_AF7_USART1 7u
#define GPIO_PUPD_UP 0x1u

#define USART_SR_PE (1u << 0)
#define USART_SR_FE (1u << 1)
#define USART_SR_NE (1u << 2)
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_UE (1u << 13)
#define USART1_IRQN 37u

#define IWDG_KEY_RELOAD 0xAAAAu
#define IWDG_KEY_ACCESS 0x5555u
#define IWDG_KEY_START 0xCCCCu
#define IWDG_LSI_HZ 32000u /* nominal; 17..47 kHz over temperature and parts */
#define IWDG_RLR_MAX 0xFFFu

#endif /* OWMR_STM32F4_H */
