"""cardiocal.calibrate"""
