"""cardiocal.discrepancy"""
