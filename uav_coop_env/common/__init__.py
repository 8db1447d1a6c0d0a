"""What every block of the environment shares, and nothing else: angles, the standard
atmosphere, the vehicle's limits, configuration checks, and the compiled sine and cosine.

The bottom floor: these modules import nothing from the rest of the package.
"""
