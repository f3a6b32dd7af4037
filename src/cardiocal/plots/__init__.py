"""cardiocal.plots"""
