from threadpoolctl import threadpool_limits

# The matrices here are small (<= 100): BLAS threads only spin, and slow small
# LU solves by up to 60x when the cores are busy (see harness/isolation.py).
threadpool_limits(limits=1)
