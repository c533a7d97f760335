/**
 * @file fw_err.h
 * @brief Error codes of the owmr firmware.
 *
 * Every firmware function that can fail returns FW_OK (0) on success or one
 * of the negative codes below. The values equal the negated Linux errno
 * numbers of the same name, so logs and host tools can print them with
 * strerror(-code), but the firmware never includes errno.h.
 */
#ifndef OWMR_FW_ERR_H
#define OWMR_FW_ERR_H

#define FW_OK 0             /**< Success. */
#define FW_EPERM (-1)       /**< Operation not permitted in the current state. */
#define FW_ENOENT (-2)      /**< No such entry (unknown id, missing item). */
#define FW_EIO (-5)         /**< Hardware or bus I/O error. */
#define FW_EAGAIN (-11)     /**< Try again: nothing ready yet, or resource busy. */
#define FW_ENOMEM (-12)     /**< Out of fixed-size storage. */
#define FW_EFAULT (-14)     /**< NULL or otherwise bad pointer argument. */
#define FW_EBUSY (-16)      /**< Device or resource busy. */
#define FW_EINVAL (-22)     /**< Invalid argument or parameter set. */
#define FW_ENOSPC (-28)     /**< No space left (queue or buffer full). */
#define FW_EDOM (-33)       /**< Argument outside the function's domain. */
#define FW_ERANGE (-34)     /**< Result out of range (saturated or rejected). */
#define FW_ENOSYS (-38)     /**< Not implemented by this port. */
#define FW_ENODATA (-61)    /**< No data available. */
#define FW_ETIME (-62)      /**< Timer expired. */
#define FW_EBADMSG (-74)    /**< Malformed message or frame. */
#define FW_EOVERFLOW (-75)  /**< Value too large for the defined type. */
#define FW_EMSGSIZE (-90)   /**< Message too long (or too short) for its type. */
#define FW_ENOTSUP (-95)    /**< Operation not supported. */
#define FW_ENOBUFS (-105)   /**< No buffer space available. */
#define FW_ETIMEDOUT (-110) /**< Operation timed out. */
#define FW_EALREADY (-114)  /**< Operation already in progress or done. */

#endif /* OWMR_FW_ERR_H */
