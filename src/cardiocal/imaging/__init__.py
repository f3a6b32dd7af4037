"""cardiocal.imaging"""
