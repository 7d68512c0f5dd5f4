//! Image metrics: MSE, RMSE, relMSE, PSNR, SSIM, FLIP, Z-test, geometric AOV metrics, idiff-style thresholds.
