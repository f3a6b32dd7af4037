"""cardiocal.fe"""
