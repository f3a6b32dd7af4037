"""cardiocal.reduced"""
